//! Printing that survives a closed pipe: `dzctl check x.toml | head -1` must not panic.
//!
//! `println!` panics when stdout is a pipe whose reader has gone (`EPIPE`; Rust ignores
//! `SIGPIPE`). [`out`] writes a line and, on any write error, marks stdout closed and drops
//! every later line: the command finishes its work (the files it writes are its product) and
//! exits with its normal status, printing nothing more. [`err`] does the same for stderr.

use std::fmt;
use std::io::Write;
use std::sync::atomic::{AtomicBool, Ordering};

static STDOUT_CLOSED: AtomicBool = AtomicBool::new(false);
static STDERR_CLOSED: AtomicBool = AtomicBool::new(false);

fn write_line(closed: &AtomicBool, w: &mut dyn Write, args: fmt::Arguments<'_>) {
    if closed.load(Ordering::Relaxed) {
        return;
    }
    if w.write_fmt(args)
        .and_then(|()| w.write_all(b"\n"))
        .and_then(|()| w.flush())
        .is_err()
    {
        closed.store(true, Ordering::Relaxed);
    }
}

/// Writes one line to stdout (nothing once stdout has failed).
pub fn out(args: fmt::Arguments<'_>) {
    write_line(&STDOUT_CLOSED, &mut std::io::stdout().lock(), args);
}

/// Writes one line to stderr (nothing once stderr has failed).
pub fn err(args: fmt::Arguments<'_>) {
    write_line(&STDERR_CLOSED, &mut std::io::stderr().lock(), args);
}

/// `println!` that does not panic on a closed stdout.
macro_rules! outln {
    ($($t:tt)*) => { $crate::print::out(format_args!($($t)*)) };
}

/// `eprintln!` that does not panic on a closed stderr.
macro_rules! errln {
    ($($t:tt)*) => { $crate::print::err(format_args!($($t)*)) };
}
