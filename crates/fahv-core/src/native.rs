//! A user controller compiled to a C-ABI function (C, a Numba `@cfunc`, a ctypes callback),
//! called from the step loop like a built-in law: no Python, no allocation per sample.
//!
//! The function's C signature:
//!
//! ```c
//! int32_t controller(double t,             /* time, s */
//!                    const double *x,      /* the 13 measured states (plant::STATE_NAMES) */
//!                    const double *ref,    /* the 12 values of REF_NAMES */
//!                    double *u,            /* out: phi_c, delta_e (rad) */
//!                    void *user_data);     /* the pointer given with the function */
//! ```
//!
//! It returns 0 on success; any other value stops the run (a failed run whose message names
//! the code and the time). Its outputs pass the limits and the finite check of
//! `control::held_output`, as a Python law's do; `u` holds NaN before each call, so an output
//! the function does not write fails the run instead of reusing the last one.

use std::ffi::c_void;

use crate::control::{held_output, Control, ControlOutput, Limits, Measurement};
use crate::error::{invalid, Result};
use crate::num::MulAdd;

/// Length of the `ref` array.
pub const NREF: usize = 12;

/// What `ref` holds, in order: V_d and its derivatives up to order 4, the same for h_d (the
/// keys of a Python controller's `ref`), then the loop's integrals of V - V_d and h - h_d.
pub const REF_NAMES: [&str; NREF] = [
    "V_d",
    "V_d_dot",
    "V_d_ddot",
    "V_d_dddot",
    "V_d_ddddot",
    "h_d",
    "h_d_dot",
    "h_d_ddot",
    "h_d_dddot",
    "h_d_ddddot",
    "int_e_V",
    "int_e_h",
];

/// The C signature above.
pub type NativeFn =
    unsafe extern "C" fn(t: f64, x: *const f64, r: *const f64, u: *mut f64, user_data: *mut c_void) -> i32;

/// The values of `REF_NAMES` at a sample.
#[inline(always)]
pub fn reference_values(m: &Measurement) -> [f64; NREF] {
    let mut r = [0.0; NREF];
    r[..5].copy_from_slice(&m.ref_v);
    r[5..10].copy_from_slice(&m.ref_h);
    r[10..].copy_from_slice(&m.int_e);
    r
}

/// A C-ABI function as the loop's controller.
pub struct Native {
    f: NativeFn,
    user_data: *mut c_void,
    limits: Option<Limits>,
}

// SAFETY: the pointers are only passed to `f`, never dereferenced here; `Native::new`'s
// contract makes the caller vouch that `f` may be called with `user_data` from another
// thread than the one that made the value (one call at a time: `control` takes `&mut self`).
unsafe impl Send for Native {}
// SAFETY: no method taking `&self` touches the pointers.
unsafe impl Sync for Native {}

impl Native {
    /// The controller calling `f` with `user_data` once per sample.
    ///
    /// # Safety
    ///
    /// For as long as the value lives: `f` has exactly the signature `NativeFn`, reads at
    /// most 13 doubles from `x` and 12 from `ref`, writes at most 2 to `u` and keeps none of
    /// these pointers; `user_data` is what `f` expects (or unused); and `f` with `user_data`
    /// may be called from any thread (never from two at once through this value).
    pub unsafe fn new(f: NativeFn, user_data: *mut c_void, limits: Option<Limits>) -> Native {
        Native { f, user_data, limits }
    }
}

impl Control for Native {
    #[inline]
    fn control<M: MulAdd>(&mut self, t: f64, m: &Measurement, _dt: f64) -> Result<ControlOutput> {
        let r = reference_values(m);
        let mut u = [f64::NAN; 2];
        // SAFETY: `new`'s contract; x has 13, r 12 and u 2 doubles, all alive over the call.
        let code = unsafe { (self.f)(t, m.x.as_ptr(), r.as_ptr(), u.as_mut_ptr(), self.user_data) };
        if code != 0 {
            return Err(invalid("controller", format!("the native controller returned error code {code}")));
        }
        held_output(u, self.limits)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::{ix, NX};
    use crate::sim::{simulate_with, Scenario};
    use crate::Vehicle;

    /// PD-like law on the errors around the trim inputs in `user_data` ([phi_c, delta_e]).
    unsafe extern "C" fn law(_t: f64, x: *const f64, r: *const f64, u: *mut f64, data: *mut c_void) -> i32 {
        let (x, r, u) = (std::slice::from_raw_parts(x, NX), std::slice::from_raw_parts(r, NREF), u as *mut [f64; 2]);
        let trim = *(data as *const [f64; 2]);
        *u = [trim[0] - 1e-4 * (x[ix::V] - r[0]), trim[1] + 1e-6 * (x[ix::H] - r[5])];
        0
    }

    unsafe extern "C" fn fails_late(t: f64, _x: *const f64, _r: *const f64, u: *mut f64, _d: *mut c_void) -> i32 {
        *u = 0.1;
        *u.add(1) = 0.0;
        if t >= 0.005 {
            7
        } else {
            0
        }
    }

    unsafe extern "C" fn writes_nothing(_t: f64, _x: *const f64, _r: *const f64, _u: *mut f64, _d: *mut c_void) -> i32 {
        0
    }

    fn case1(duration: f64) -> Scenario {
        let mut sc = Scenario::from_trim(Vehicle::parker2007(), 7710.0, 85000.0, 100.0, 2000.0).unwrap();
        sc.sim.duration = duration;
        sc
    }

    #[test]
    fn the_native_law_is_the_same_law_as_a_closure_bitwise() {
        let sc = case1(0.2);
        let mut trim = sc.u0;
        let native = unsafe { Native::new(law, &mut trim as *mut [f64; 2] as *mut c_void, None) };
        let a = simulate_with(&sc, native, &|| false).unwrap();
        let closure = crate::control::External {
            law: |_t: f64, m: &Measurement| {
                let r = reference_values(m);
                Ok([sc.u0[0] - 1e-4 * (m.x[ix::V] - r[0]), sc.u0[1] + 1e-6 * (m.x[ix::H] - r[5])])
            },
            limits: None,
        };
        let b = simulate_with(&sc, closure, &|| false).unwrap();
        assert!(a.success, "{}", a.message);
        for (x, y) in [(&a.record.states, &b.record.states), (&a.record.inputs, &b.record.inputs)] {
            for i in 0..x.channels() {
                assert_eq!(x.channel(i), y.channel(i));
            }
        }
    }

    #[test]
    fn a_nonzero_code_stops_the_run_naming_code_and_time() {
        let o = simulate_with(&case1(0.05), unsafe { Native::new(fails_late, std::ptr::null_mut(), None) }, &|| false)
            .unwrap();
        assert!(!o.success);
        assert!(o.message.contains("error code 7") && o.message.contains("t = 0.005 s"), "{}", o.message);
        assert_eq!(o.steps, 5);
    }

    #[test]
    fn an_output_not_written_fails_the_run() {
        let ctrl = unsafe { Native::new(writes_nothing, std::ptr::null_mut(), None) };
        let o = simulate_with(&case1(0.05), ctrl, &|| false).unwrap();
        assert!(!o.success && o.message.contains("non-finite") && o.message.contains("t = 0 s"), "{}", o.message);
    }

    #[test]
    fn the_reference_values_follow_their_names() {
        let m = Measurement {
            x: [0.0; NX],
            ref_v: [1.0, 2.0, 3.0, 4.0, 5.0],
            ref_h: [6.0, 7.0, 8.0, 9.0, 10.0],
            int_e: [11.0, 12.0],
        };
        let r = reference_values(&m);
        assert_eq!(REF_NAMES.iter().position(|n| *n == "h_d"), Some(5));
        assert_eq!(r.to_vec(), (1..=12).map(f64::from).collect::<Vec<_>>());
    }
}
