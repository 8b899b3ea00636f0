//! A `#![no_std]` crate (no `alloc` either) built on a generated module: the UR5's
//! straight-line kinematics and dynamics, callable in any `Scalar` (here `f64` and `f32`)
//! and through `udq_runtime::Kinodynamics` (`ur5::Robot`).

#![no_std]

#[allow(clippy::all, dead_code)]
pub mod ur5 {
    include!(concat!(env!("OUT_DIR"), "/ur5.rs"));
}

/// Inverse dynamics in single precision, e.g. for a microcontroller without an FPU for
/// `f64`.
pub fn rnea_f32(q: &[f32; 6], qd: &[f32; 6], qdd: &[f32; 6]) -> [f32; 6] {
    let mut tau = [0.0f32; 6];
    ur5::rnea(q, qd, qdd, &mut tau);
    tau
}

/// The same in double precision.
pub fn rnea_f64(q: &[f64; 6], qd: &[f64; 6], qdd: &[f64; 6]) -> [f64; 6] {
    let mut tau = [0.0f64; 6];
    ur5::rnea(q, qd, qdd, &mut tau);
    tau
}

/// With this feature the crate brings its own panic handler, as a firmware crate does; it
/// builds only if nothing in the dependency graph links `std` (whose handler would be a
/// second one).
#[cfg(feature = "panic-handler")]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    loop {}
}
