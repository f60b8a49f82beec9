//! Output folders that are either complete or visibly not: written in a temporary sibling,
//! locked against a concurrent writer, and renamed into place with a manifest.
//!
//! [`OutputDir::begin`] on `out/x`:
//!
//! 1. takes an exclusive lock on `out/.x.lock` ([`std::fs::File::try_lock`], an advisory
//!    `flock` on Unix): a second writer of `out/x` fails at once with [`OutDirError::Locked`]
//!    naming the process that holds it. The operating system releases the lock when the holder
//!    dies, even by `kill -9`; the lock file then still names the dead holder, and the next
//!    writer reports it ([`OutputDir::stale`]) before it takes over;
//! 2. creates `out/.x.partial-<pid>-<nanos>/`, where every file is written
//!    ([`OutputDir::path`]). It is on the same file system as `out/x`, so the final rename is
//!    atomic.
//!
//! [`OutputDir::commit`] writes `manifest.json` (tool, version, command line, input files with
//! their SHA-256, start and end time, `"complete": true`, every file with its size), then
//! renames the folder to `out/x`; a previous `out/x` is moved aside first and deleted after.
//! Dropping an [`OutputDir`] without commit (an error) deletes the partial folder. A killed
//! process leaves `out/.x.partial-…` (hidden, named partial, without `manifest.json`) and, if it
//! was replacing an earlier output, that earlier `out/x` untouched.
//!
//! A folder that already exists at `out/x` is replaced only when it is empty or looks like a
//! dzctl output (it has a dzctl `manifest.json`, or holds only file names that dzctl writes);
//! anything else is refused with [`OutDirError::NotAnOutput`], so `--out ~` cannot delete a home
//! folder.

use std::fmt;
use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

/// Name of the manifest that marks a complete output folder.
pub const MANIFEST: &str = "manifest.json";

/// Longest accepted folder name taken from a file (`name` of a scenario or sweep), in bytes;
/// leaves room for the `.NAME.partial-PID-NANOS` sibling within the usual 255-byte limit.
pub const MAX_NAME_BYTES: usize = 150;

/// Why an output folder could not be prepared or committed.
#[derive(Debug)]
pub enum OutDirError {
    /// Another process is writing the same folder.
    Locked {
        /// The folder.
        path: PathBuf,
        /// What the lock file says about the holder.
        holder: String,
    },
    /// The folder exists and does not look like a dzctl output; it is left alone.
    NotAnOutput {
        /// The folder.
        path: PathBuf,
        /// Why it is not replaced.
        why: String,
    },
    /// A file system operation failed.
    Io {
        /// The path it failed on.
        path: PathBuf,
        /// The error.
        error: std::io::Error,
    },
}

impl fmt::Display for OutDirError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            OutDirError::Locked { path, holder } => write!(
                f,
                "{}: another dzctl is writing this folder ({holder}); wait for it or choose \
                 another output folder",
                path.display()
            ),
            OutDirError::NotAnOutput { path, why } => write!(
                f,
                "{}: {why}; it is not replaced (choose another output folder, or empty it)",
                path.display()
            ),
            OutDirError::Io { path, error } => write!(f, "{}: {error}", path.display()),
        }
    }
}

impl std::error::Error for OutDirError {}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> OutDirError + '_ {
    move |error| OutDirError::Io {
        path: path.to_path_buf(),
        error,
    }
}

/// Checks that `name` (a scenario's or sweep's `name`) can be used as one folder name: not
/// empty, at most [`MAX_NAME_BYTES`] bytes, no path separator, not starting with `.` (so not
/// `.` or `..` either), no control character and none of `\ / : * ? " < > |`.
///
/// # Errors
/// A [`NameError`]: its text is the reason, to be put after the field and value.
pub fn check_name(name: &str) -> Result<(), NameError> {
    if name.is_empty() {
        return Err(NameError::Empty);
    }
    if name.len() > MAX_NAME_BYTES {
        return Err(NameError::TooLong { bytes: name.len() });
    }
    if name.starts_with('.') {
        return Err(NameError::Dot);
    }
    if let Some(c) = name
        .chars()
        .find(|c| c.is_control() || "/\\:*?\"<>|".contains(*c))
    {
        return Err(NameError::Char(c));
    }
    Ok(())
}

/// Why a name cannot be a folder name ([`check_name`]).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum NameError {
    /// The name is empty.
    #[error("is empty")]
    Empty,
    /// The name is too long.
    #[error("is {bytes} bytes long, at most {MAX_NAME_BYTES} are allowed")]
    TooLong {
        /// Its length in bytes.
        bytes: usize,
    },
    /// The name starts with `.`.
    #[error("starts with `.` (a name is not a path)")]
    Dot,
    /// The name contains a path separator, a reserved or a control character.
    #[error("contains {0:?} (a name is not a path; use letters, digits, `-` and `_`)")]
    Char(char),
}

/// Why a folder is not a complete dzctl output ([`OutputManifest::verify`]).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ManifestError {
    /// `manifest.json` cannot be read.
    #[error("no readable {MANIFEST} ({source}): not a complete dzctl output folder")]
    Unreadable {
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// `manifest.json` is not a manifest.
    #[error("{MANIFEST} is malformed: {source}")]
    Malformed {
        /// The parser's error.
        #[source]
        source: serde_json::Error,
    },
    /// The manifest is not dzctl's or does not say complete.
    #[error("{MANIFEST} does not mark a complete dzctl output")]
    Incomplete,
    /// A listed file has another size.
    #[error("{path} has {bytes} bytes, {MANIFEST} says {listed} (truncated or changed)")]
    Size {
        /// The file, relative to the folder.
        path: String,
        /// Its size.
        bytes: u64,
        /// The manifest's size.
        listed: u64,
    },
    /// A listed file cannot be read.
    #[error("{path} is listed in {MANIFEST}: {source}")]
    Missing {
        /// The file, relative to the folder.
        path: String,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
}

/// One input file of a run, with its content hash.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct InputFile {
    /// The path as given (or a label such as `scenarios/paper-case1.toml (embedded)`).
    pub path: String,
    /// SHA-256 of the content, lower-case hex.
    pub sha256: String,
    /// Size in bytes.
    pub bytes: u64,
}

impl InputFile {
    /// An input from its content.
    #[must_use]
    pub fn from_bytes(path: impl Into<String>, content: &[u8]) -> Self {
        Self {
            path: path.into(),
            sha256: sha256_hex(content),
            bytes: content.len() as u64,
        }
    }

    /// Reads and hashes `path`.
    ///
    /// # Errors
    /// The file cannot be read.
    pub fn read(path: &Path) -> Result<Self, OutDirError> {
        let content = std::fs::read(path).map_err(io(path))?;
        Ok(Self::from_bytes(path.display().to_string(), &content))
    }
}

/// SHA-256 (FIPS 180-4) of `data` as lower-case hex.
#[must_use]
pub fn sha256_hex(data: &[u8]) -> String {
    let d = Sha256::digest(data);
    d.iter().map(|b| format!("{b:02x}")).collect()
}

/// One file of a committed folder.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct FileEntry {
    /// Path relative to the folder, with `/`.
    pub path: String,
    /// Size in bytes.
    pub bytes: u64,
}

/// `manifest.json`: what ran, and the proof that the folder is complete.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OutputManifest {
    /// Always `dzctl`.
    pub tool: String,
    /// Version of the program that wrote the folder.
    pub version: String,
    /// The subcommand (`run`, `reproduce`, `sweep`, …).
    pub command: String,
    /// The command line.
    pub args: Vec<String>,
    /// The input files and their hashes.
    pub inputs: Vec<InputFile>,
    /// Start, UTC, RFC 3339.
    pub started: String,
    /// End (just before the rename), UTC, RFC 3339.
    pub finished: String,
    /// Always `true`: a folder without it is not complete.
    pub complete: bool,
    /// Every other file in the folder, sorted by path.
    pub files: Vec<FileEntry>,
}

impl OutputManifest {
    /// Reads `dir/manifest.json` and checks that it says complete and that every file it lists
    /// exists with its size.
    ///
    /// # Errors
    /// A [`ManifestError`]: what is missing or differs, in one line.
    pub fn verify(dir: &Path) -> Result<Self, ManifestError> {
        let p = dir.join(MANIFEST);
        let text =
            std::fs::read_to_string(&p).map_err(|source| ManifestError::Unreadable { source })?;
        let m: Self =
            serde_json::from_str(&text).map_err(|source| ManifestError::Malformed { source })?;
        if m.tool != "dzctl" || !m.complete {
            return Err(ManifestError::Incomplete);
        }
        for f in &m.files {
            let got = std::fs::metadata(dir.join(&f.path)).map(|md| md.len());
            match got {
                Ok(b) if b == f.bytes => {}
                Ok(bytes) => {
                    return Err(ManifestError::Size {
                        path: f.path.clone(),
                        bytes,
                        listed: f.bytes,
                    })
                }
                Err(source) => {
                    return Err(ManifestError::Missing {
                        path: f.path.clone(),
                        source,
                    })
                }
            }
        }
        Ok(m)
    }
}

/// What the caller tells [`OutputDir::commit`] about the run.
#[derive(Clone, Debug, Default)]
pub struct Provenance {
    /// The subcommand.
    pub command: String,
    /// The command line.
    pub args: Vec<String>,
    /// The input files.
    pub inputs: Vec<InputFile>,
}

/// Days since 1970-01-01 to (year, month, day) in the proleptic Gregorian calendar:
/// H. Hinnant, "chrono-Compatible Low-Level Date Algorithms", `civil_from_days`.
fn civil_from_days(z: i64) -> (i64, u32, u32) {
    let z = z + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let y = yoe + era * 400;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    (if m <= 2 { y + 1 } else { y }, m, d)
}

/// `t` as RFC 3339 UTC with milliseconds (`2026-12-15T12:34:56.789Z`).
#[must_use]
pub fn rfc3339(t: SystemTime) -> String {
    let d = t.duration_since(UNIX_EPOCH).unwrap_or_default();
    let secs = d.as_secs() as i64;
    let (y, mo, da) = civil_from_days(secs.div_euclid(86_400));
    let s = secs.rem_euclid(86_400);
    format!(
        "{y:04}-{mo:02}-{da:02}T{:02}:{:02}:{:02}.{:03}Z",
        s / 3600,
        (s / 60) % 60,
        s % 60,
        d.subsec_millis()
    )
}

/// File names dzctl writes into an output folder; a folder holding only these (and no
/// manifest, from an older dzctl) may be replaced.
const KNOWN_NAMES: [&str; 19] = [
    "timeseries.csv",
    "observer.png",
    "observer.svg",
    "controller.png",
    "controller.svg",
    "claims.md",
    "claims.json",
    "runs.csv",
    "sweep.json",
    "summary.json",
    "summary.md",
    "histograms.png",
    "histograms.svg",
    "traces",
    "study.csv",
    "study.md",
    "study.png",
    "study.svg",
    "index.md",
];

fn looks_like_output(dir: &Path) -> Result<(), OutDirError> {
    if dir.join(MANIFEST).is_file() {
        let text = std::fs::read_to_string(dir.join(MANIFEST)).unwrap_or_default();
        let is_ours = serde_json::from_str::<serde_json::Value>(&text)
            .ok()
            .and_then(|v| v.get("tool").and_then(|t| t.as_str().map(|s| s == "dzctl")))
            .unwrap_or(false);
        return if is_ours {
            Ok(())
        } else {
            Err(OutDirError::NotAnOutput {
                path: dir.to_path_buf(),
                why: format!("its {MANIFEST} was not written by dzctl"),
            })
        };
    }
    for e in std::fs::read_dir(dir).map_err(io(dir))? {
        let e = e.map_err(io(dir))?;
        let n = e.file_name().to_string_lossy().into_owned();
        let known = KNOWN_NAMES.contains(&n.as_str())
            || (n.starts_with("traces-") && (n.ends_with(".png") || n.ends_with(".svg")));
        if !known {
            return Err(OutDirError::NotAnOutput {
                path: dir.to_path_buf(),
                why: format!("it exists and holds `{n}`, which dzctl does not write"),
            });
        }
    }
    Ok(())
}

/// An output folder being written; see the module documentation.
#[derive(Debug)]
pub struct OutputDir {
    final_path: PathBuf,
    partial: PathBuf,
    lock_path: PathBuf,
    lock: Option<File>,
    started: SystemTime,
    stale: Option<String>,
    done: bool,
}

impl OutputDir {
    /// Locks `final_path` and creates its partial sibling (creating the parent folders).
    ///
    /// # Errors
    /// [`OutDirError::Locked`] when another process writes the same folder,
    /// [`OutDirError::NotAnOutput`] when `final_path` exists and is not a dzctl output,
    /// [`OutDirError::Io`] otherwise.
    pub fn begin(final_path: &Path) -> Result<Self, OutDirError> {
        let name = final_path
            .file_name()
            .filter(|n| *n != "." && *n != "..")
            .map(|n| n.to_string_lossy().into_owned())
            .ok_or_else(|| OutDirError::NotAnOutput {
                path: final_path.to_path_buf(),
                why: "does not end in a folder name".into(),
            })?;
        let parent = match final_path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        std::fs::create_dir_all(&parent).map_err(io(&parent))?;
        let lock_path = parent.join(format!(".{name}.lock"));
        let (lock, previous) = Self::lock(&lock_path, final_path)?;
        let usable = if final_path.exists() && !final_path.is_dir() {
            Err(OutDirError::NotAnOutput {
                path: final_path.to_path_buf(),
                why: "is a file, not a folder".into(),
            })
        } else if final_path.exists() {
            looks_like_output(final_path)
        } else {
            Ok(())
        };
        if let Err(e) = usable {
            // Nothing was started: do not leave a lock file of ours beside someone's folder.
            if previous.trim().is_empty() {
                let _ = std::fs::remove_file(&lock_path);
            }
            drop(lock);
            return Err(e);
        }
        let started = SystemTime::now();
        let nanos = started
            .duration_since(UNIX_EPOCH)
            .unwrap_or_default()
            .as_nanos();
        let pid = std::process::id();
        let partial = parent.join(format!(".{name}.partial-{pid}-{nanos}"));
        let mut this = Self {
            final_path: final_path.to_path_buf(),
            partial,
            lock_path,
            lock: Some(lock),
            started,
            stale: None,
            done: false,
        };
        if !previous.trim().is_empty() {
            let field = |k: &str| {
                previous
                    .lines()
                    .find_map(|l| l.strip_prefix(k))
                    .unwrap_or("?")
                    .to_string()
            };
            this.stale = Some(format!(
                "{}: an earlier dzctl (process {}, started {}) did not finish writing it; its \
                 partial output {} is left as it was and not used",
                final_path.display(),
                field("pid="),
                field("started="),
                parent.join(field("partial=")).display()
            ));
        }
        // Record the holder, then create the partial folder.
        let info = format!(
            "pid={pid}\nstarted={}\npartial={}\n",
            rfc3339(started),
            this.partial
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default()
        );
        if let Some(f) = this.lock.as_mut() {
            let w = f
                .set_len(0)
                .and_then(|()| f.seek(SeekFrom::Start(0)))
                .and_then(|_| f.write_all(info.as_bytes()))
                .and_then(|()| f.sync_all());
            w.map_err(io(&this.lock_path))?;
        }
        std::fs::create_dir(&this.partial).map_err(io(&this.partial))?;
        Ok(this)
    }

    /// Opens and locks the lock file; returns it and what a previous holder left in it.
    fn lock(lock_path: &Path, final_path: &Path) -> Result<(File, String), OutDirError> {
        for _ in 0..8 {
            let mut f = OpenOptions::new()
                .read(true)
                .write(true)
                .create(true)
                .truncate(false)
                .open(lock_path)
                .map_err(io(lock_path))?;
            match f.try_lock() {
                Ok(()) => {}
                Err(std::fs::TryLockError::WouldBlock) => {
                    let mut s = String::new();
                    let _ = f.read_to_string(&mut s);
                    let pid = s.lines().find_map(|l| l.strip_prefix("pid="));
                    let started = s.lines().find_map(|l| l.strip_prefix("started="));
                    let holder = match (pid, started) {
                        (Some(p), Some(t)) => format!("process {p}, started {t}"),
                        _ => format!("lock {}", lock_path.display()),
                    };
                    return Err(OutDirError::Locked {
                        path: final_path.to_path_buf(),
                        holder,
                    });
                }
                Err(std::fs::TryLockError::Error(e)) => return Err(io(lock_path)(e)),
            }
            // The holder before us may have deleted the file after we opened it: then our lock
            // is on a file nobody else sees, so open again.
            if Self::same_file(&f, lock_path) {
                let mut s = String::new();
                f.read_to_string(&mut s).map_err(io(lock_path))?;
                return Ok((f, s));
            }
        }
        Err(OutDirError::Locked {
            path: final_path.to_path_buf(),
            holder: format!("lock {} keeps changing", lock_path.display()),
        })
    }

    #[cfg(unix)]
    fn same_file(f: &File, p: &Path) -> bool {
        use std::os::unix::fs::MetadataExt;
        match (f.metadata(), std::fs::metadata(p)) {
            (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
            _ => false,
        }
    }

    #[cfg(not(unix))]
    fn same_file(_f: &File, p: &Path) -> bool {
        p.exists()
    }

    /// The folder to write into (the partial sibling).
    #[must_use]
    pub fn path(&self) -> &Path {
        &self.partial
    }

    /// The folder the output will have after [`OutputDir::commit`].
    #[must_use]
    pub fn final_path(&self) -> &Path {
        &self.final_path
    }

    /// A message about an earlier writer of the same folder that died without finishing, to
    /// be shown to the user (the output is written anyway).
    #[must_use]
    pub fn stale(&self) -> Option<&str> {
        self.stale.as_deref()
    }

    fn list_files(root: &Path, dir: &Path, out: &mut Vec<FileEntry>) -> Result<(), OutDirError> {
        for e in std::fs::read_dir(dir).map_err(io(dir))? {
            let e = e.map_err(io(dir))?;
            let p = e.path();
            let md = e.metadata().map_err(io(&p))?;
            if md.is_dir() {
                Self::list_files(root, &p, out)?;
            } else {
                let rel = p
                    .strip_prefix(root)
                    .unwrap_or(&p)
                    .components()
                    .map(|c| c.as_os_str().to_string_lossy().into_owned())
                    .collect::<Vec<_>>()
                    .join("/");
                if rel != MANIFEST {
                    out.push(FileEntry {
                        path: rel,
                        bytes: md.len(),
                    });
                }
            }
        }
        Ok(())
    }

    /// Writes `manifest.json` and renames the folder into place, replacing a previous output.
    ///
    /// # Errors
    /// I/O errors; the previous output is then still in place (or, if the failure came between
    /// the two renames, beside it as `.NAME.old-…`, named in the error).
    pub fn commit(mut self, prov: &Provenance) -> Result<OutputManifest, OutDirError> {
        let mut files = Vec::new();
        Self::list_files(&self.partial, &self.partial, &mut files)?;
        files.sort_by(|a, b| a.path.cmp(&b.path));
        let m = OutputManifest {
            tool: "dzctl".into(),
            version: env!("CARGO_PKG_VERSION").into(),
            command: prov.command.clone(),
            args: prov.args.clone(),
            inputs: prov.inputs.clone(),
            started: rfc3339(self.started),
            finished: rfc3339(SystemTime::now()),
            complete: true,
            files,
        };
        let mp = self.partial.join(MANIFEST);
        let text = serde_json::to_string_pretty(&m).map_err(|e| OutDirError::Io {
            path: mp.clone(),
            error: std::io::Error::other(e),
        })?;
        let mut f = File::create(&mp).map_err(io(&mp))?;
        f.write_all(text.as_bytes())
            .and_then(|()| f.write_all(b"\n"))
            .and_then(|()| f.sync_all())
            .map_err(io(&mp))?;
        drop(f);
        let old = if self.final_path.exists() {
            let name = self
                .partial
                .file_name()
                .map(|n| n.to_string_lossy().replacen(".partial-", ".old-", 1))
                .unwrap_or_else(|| ".old".into());
            let old = self.partial.with_file_name(name);
            std::fs::rename(&self.final_path, &old).map_err(io(&self.final_path))?;
            Some(old)
        } else {
            None
        };
        if let Err(e) = std::fs::rename(&self.partial, &self.final_path) {
            let path = old.clone().unwrap_or_else(|| self.final_path.clone());
            return Err(OutDirError::Io { path, error: e });
        }
        self.done = true;
        if let Some(old) = old {
            let _ = std::fs::remove_dir_all(&old);
        }
        self.release();
        Ok(m)
    }

    /// Deletes the lock file (while still holding the lock) and unlocks.
    fn release(&mut self) {
        if let Some(f) = self.lock.take() {
            let _ = std::fs::remove_file(&self.lock_path);
            drop(f);
        }
    }
}

impl Drop for OutputDir {
    fn drop(&mut self) {
        if !self.done {
            let _ = std::fs::remove_dir_all(&self.partial);
        }
        self.release();
    }
}

/// Writes `path` through a temporary sibling and a rename, so that readers see the old or the
/// new content, never a part.
///
/// # Errors
/// I/O errors naming the path.
pub fn write_atomic(path: &Path, content: &[u8]) -> Result<(), OutDirError> {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.partial-{}", std::process::id()));
    let mut f = File::create(&tmp).map_err(io(&tmp))?;
    f.write_all(content)
        .and_then(|()| f.sync_all())
        .map_err(io(&tmp))?;
    drop(f);
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        io(path)(e)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("dzctl-outdir-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn prov() -> Provenance {
        Provenance {
            command: "test".into(),
            args: vec!["a".into()],
            inputs: vec![InputFile::from_bytes("x.toml", b"abc")],
        }
    }

    #[test]
    fn civil_dates_match_known_days() {
        assert_eq!(civil_from_days(0), (1970, 1, 1));
        assert_eq!(civil_from_days(11_016), (2000, 2, 29));
        assert_eq!(civil_from_days(-1), (1969, 12, 31));
        assert_eq!(civil_from_days(20_802), (2026, 12, 15));
        let t = UNIX_EPOCH + std::time::Duration::from_millis(951_782_400_123);
        assert_eq!(rfc3339(t), "2000-02-29T00:00:00.123Z");
    }

    #[test]
    fn sha256_of_abc_is_the_fips_example() {
        assert_eq!(
            sha256_hex(b"abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
    }

    #[test]
    fn names_that_are_paths_are_rejected() {
        for bad in [
            "", "../../x", "/abs", "a/b", "a\\b", ".", "..", ".hidden", "a\nb", "a\0b", "c:d",
        ] {
            assert!(check_name(bad).is_err(), "{bad:?} accepted");
        }
        assert!(check_name(&"x".repeat(MAX_NAME_BYTES + 1)).is_err());
        for good in ["paper-case1", "case_2", "x", "sweep-α"] {
            assert_eq!(check_name(good), Ok(()), "{good}");
        }
    }

    #[test]
    fn commit_renames_into_place_with_a_manifest_and_replaces_the_old() {
        let d = tmp("commit");
        let fin = d.join("case");
        let o = OutputDir::begin(&fin).unwrap();
        std::fs::write(o.path().join("a.csv"), "1,2\n").unwrap();
        std::fs::create_dir(o.path().join("traces")).unwrap();
        std::fs::write(o.path().join("traces/r.csv"), "x").unwrap();
        assert!(
            !fin.exists(),
            "the final folder must not exist before commit"
        );
        let m = o.commit(&prov()).unwrap();
        assert!(m.complete);
        assert_eq!(
            m.files,
            vec![
                FileEntry {
                    path: "a.csv".into(),
                    bytes: 4
                },
                FileEntry {
                    path: "traces/r.csv".into(),
                    bytes: 1
                }
            ]
        );
        assert_eq!(OutputManifest::verify(&fin).unwrap(), m);
        // A second output replaces the first entirely; no siblings are left.
        let o = OutputDir::begin(&fin).unwrap();
        assert!(o.stale().is_none());
        std::fs::write(o.path().join("b.csv"), "3\n").unwrap();
        o.commit(&prov()).unwrap();
        assert!(!fin.join("a.csv").exists());
        assert!(fin.join("b.csv").exists());
        let names: Vec<String> = std::fs::read_dir(&d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert_eq!(names, vec!["case".to_string()]);
        // A truncated file is detected.
        std::fs::write(fin.join("b.csv"), "").unwrap();
        let e = OutputManifest::verify(&fin).unwrap_err();
        assert!(
            matches!(&e, ManifestError::Size { bytes: 0, .. })
                && e.to_string().contains("truncated"),
            "{e}"
        );
    }

    #[test]
    fn a_second_writer_is_refused_and_a_dropped_one_leaves_nothing() {
        let d = tmp("lock");
        let fin = d.join("case");
        let first = OutputDir::begin(&fin).unwrap();
        let e = OutputDir::begin(&fin).unwrap_err();
        let msg = e.to_string();
        assert!(matches!(e, OutDirError::Locked { .. }), "{msg}");
        assert!(
            msg.contains(&format!("process {}", std::process::id())),
            "{msg}"
        );
        let partial = first.path().to_path_buf();
        drop(first);
        assert!(!partial.exists() && !fin.exists());
        // Unlocked again.
        let again = OutputDir::begin(&fin).unwrap();
        assert!(again.stale().is_none());
    }

    #[test]
    fn a_lock_left_by_a_dead_writer_is_reported() {
        let d = tmp("stale");
        let fin = d.join("case");
        std::fs::write(
            d.join(".case.lock"),
            "pid=999999999\nstarted=2026-01-01T00:00:00.000Z\npartial=.case.partial-1-2\n",
        )
        .unwrap();
        let o = OutputDir::begin(&fin).unwrap();
        let s = o.stale().expect("the stale lock must be reported");
        assert!(
            s.contains("process 999999999") && s.contains(".case.partial-1-2"),
            "{s}"
        );
    }

    #[test]
    fn folders_that_are_not_outputs_are_not_replaced() {
        let d = tmp("foreign");
        let fin = d.join("home");
        std::fs::create_dir(&fin).unwrap();
        std::fs::write(fin.join("thesis.tex"), "x").unwrap();
        let e = OutputDir::begin(&fin).unwrap_err();
        assert!(matches!(e, OutDirError::NotAnOutput { .. }), "{e}");
        assert!(e.to_string().contains("thesis.tex"), "{e}");
        assert!(fin.join("thesis.tex").exists());
        assert!(
            !d.join(".home.lock").exists(),
            "a lock file was left beside it"
        );
        assert!(OutputDir::begin(&d.join("..")).is_err());
        // A legacy output (known names only) may be replaced.
        let legacy = d.join("legacy");
        std::fs::create_dir(&legacy).unwrap();
        std::fs::write(legacy.join("timeseries.csv"), "t\n").unwrap();
        OutputDir::begin(&legacy).unwrap().commit(&prov()).unwrap();
        assert!(!legacy.join("timeseries.csv").exists());
    }
}
