//! A firmware-like image: a reset handler that builds the paper's controller (Table 1, case 2)
//! and calls `Controller::step` forever on a measurement read from memory, writing the input to
//! memory (volatile, so nothing is optimised away). Measured in docs/embedded.md.
#![no_std]
#![no_main]

use core::ptr::{addr_of, addr_of_mut};

use dzctl_core::{Controller, InitialState, KnownTerms, Mode, Options, Params};

/// Stand-ins for the ADC and DAC registers.
static mut MEASUREMENT: f64 = 0.0;
static mut COMMAND: f64 = 0.01;
static mut INPUT: f64 = 0.0;

/// One sample: the function whose size and stack are measured.
#[no_mangle]
#[inline(never)]
pub fn dzctl_fw_step(c: &mut Controller, x1: f64, r: f64, dt: f64) -> f64 {
    let known = KnownTerms {
        f_1a: -(3.0 - x1) / 2.0,
        f_1b: 0.0,
        f_2c: 0.0,
    };
    c.step(x1, r, known, dt).u()
}

/// Reset handler.
#[no_mangle]
pub extern "C" fn reset() -> ! {
    let p = Params {
        eps: 0.003,
        k_o: 0.2,
        a_2: 10.0,
        gamma_a: 1.0,
        gamma_b: 1.0,
        k_c1: 0.00005,
        k_c2: 0.4,
        tau_t1: 0.001,
        k_f: 0.0031,
        a_m: 2.0,
        b_m: 10.0,
        u_min: 0.0,
        u_max: 0.2,
        f1a_floor: 1e-6,
    };
    let init = InitialState {
        x1_hat: 0.0,
        x2_hat: 0.0,
        theta_hat: [0.0; 2],
        t1f: 0.0,
        z1: 0.0,
        y_d: 0.0,
    };
    let Ok(mut c) = Controller::new(p, init, Mode::Auto, Options::default()) else {
        loop {}
    };
    loop {
        // SAFETY-free volatile access through raw pointers to the statics.
        let x1 = unsafe { core::ptr::read_volatile(addr_of!(MEASUREMENT)) };
        let r = unsafe { core::ptr::read_volatile(addr_of!(COMMAND)) };
        let u = dzctl_fw_step(&mut c, x1, r, 0.01);
        unsafe { core::ptr::write_volatile(addr_of_mut!(INPUT), u) };
    }
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo<'_>) -> ! {
    loop {}
}
