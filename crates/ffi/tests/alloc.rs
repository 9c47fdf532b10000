//! `dualctl_controller_step` (and reset, reset_estimate, estimate, the
//! trajectory's sample and reference, and the error paths with their
//! messages) allocates nothing: a counting global
//! allocator, in a test binary of its own.
#![allow(unsafe_code)]

use dualctl_ffi::dualctl_status::*;
use dualctl_ffi::*;
use std::ptr::{null, null_mut};

#[path = "../../core/tests/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::allocations;

/// A zeroed C struct of type `$t` with its `size` set (inside `unsafe`).
macro_rules! sized {
    ($t:ty) => {{
        let mut v: $t = std::mem::zeroed();
        v.size = std::mem::size_of::<$t>();
        v
    }};
}

#[test]
fn step_reset_and_errors_allocate_nothing() {
    for kind in [
        dualctl_kind::DUALCTL_KIND_UT_DUA,
        dualctl_kind::DUALCTL_KIND_EKF_DUA,
        dualctl_kind::DUALCTL_KIND_NTNA,
        dualctl_kind::DUALCTL_KIND_PI,
        dualctl_kind::DUALCTL_KIND_CE_RLS,
    ] {
        for safety in [0, 1] {
            // SAFETY (all calls): valid pointers, sizes set.
            unsafe {
                let mut cfg: dualctl_config = std::mem::zeroed();
                cfg.size = std::mem::size_of::<dualctl_config>();
                assert_eq!(dualctl_config_default(&mut cfg), DUALCTL_OK);
                cfg.kind = kind as u32;
                cfg.safety = safety;
                cfg.torque_limit = 5.0;
                let mut c = null_mut();
                let building = allocations();
                assert_eq!(dualctl_controller_new(&cfg, &mut c), DUALCTL_OK);
                assert!(
                    allocations() > building,
                    "the counter counts (new allocates)"
                );
                let mut m = sized!(dualctl_measurement);
                let mut r = sized!(dualctl_reference);
                let mut o = sized!(dualctl_output);
                let mut bad = o;
                bad.size = 3;
                let mut buf = [0 as std::ffi::c_char; 64];
                let mut n = 0usize;
                assert_eq!(dualctl_controller_parameters(c, &mut n), DUALCTL_OK);
                let (mut z, mut p) = (vec![0.0; n], vec![0.0; n * n]);
                let mut tcfg: dualctl_trajectory_config = std::mem::zeroed();
                tcfg.size = std::mem::size_of::<dualctl_trajectory_config>();
                assert_eq!(dualctl_trajectory_default(&mut tcfg), DUALCTL_OK);
                let mut tr = null_mut();
                assert_eq!(dualctl_trajectory_new(&tcfg, &mut tr), DUALCTL_OK);
                let mut s: dualctl_ref_sample = std::mem::zeroed();
                let before = allocations();
                for k in 0..3000 {
                    let t = k as f64 * cfg.period;
                    // The sampler, a little past its stored nodes too (42 s).
                    let tt = t % 50.0;
                    assert_eq!(
                        dualctl_trajectory_reference(tr, tt, cfg.period, &mut r),
                        DUALCTL_OK
                    );
                    assert_eq!(dualctl_trajectory_sample(tr, tt, &mut s), DUALCTL_OK);
                    assert_eq!(
                        dualctl_trajectory_sample(tr, f64::NAN, &mut s),
                        DUALCTL_ERR_ARGUMENT
                    );
                    m.pose = [r.now.pose[0] - 0.01, r.now.pose[1] + 0.01, r.now.pose[2]];
                    m.nu = if k % 40 == 5 {
                        [f64::NAN, f64::NAN]
                    } else {
                        [4.8 + 0.01 * (k as f64).sin(), 4.8]
                    };
                    m.has_applied_torque = (k % 7 == 0) as u32;
                    assert_eq!(dualctl_controller_step(c, t, &m, &r, &mut o), DUALCTL_OK);
                    assert!(o.torque[0].is_finite());
                    // The error paths format their message into a fixed buffer.
                    assert_eq!(
                        dualctl_controller_step(c, t, &m, &r, &mut bad),
                        DUALCTL_ERR_SIZE
                    );
                    assert_eq!(
                        dualctl_controller_step(null_mut(), t, &m, &r, &mut o),
                        DUALCTL_ERR_NULL
                    );
                    assert!(dualctl_last_error(buf.as_mut_ptr(), buf.len()) > 0);
                    if k % 100 == 0 {
                        let e = dualctl_controller_estimate(
                            c,
                            z.as_mut_ptr(),
                            n,
                            p.as_mut_ptr(),
                            n * n,
                        );
                        assert!(e == DUALCTL_OK || e == DUALCTL_ERR_NOT_ADAPTIVE);
                        if e == DUALCTL_OK {
                            let s = dualctl_controller_reset_estimate(
                                c,
                                z.as_ptr(),
                                n,
                                p.as_ptr(),
                                n * n,
                            );
                            assert_eq!(s, DUALCTL_OK);
                        }
                        assert_eq!(
                            dualctl_controller_estimate(
                                c,
                                z.as_mut_ptr(),
                                n + 1,
                                p.as_mut_ptr(),
                                n * n
                            ),
                            if n == 0 {
                                DUALCTL_ERR_NOT_ADAPTIVE
                            } else {
                                DUALCTL_ERR_ARGUMENT
                            }
                        );
                    }
                    if k % 1000 == 999 {
                        let s = dualctl_controller_reset_estimate(c, null(), 0, null(), 0);
                        assert!(s == DUALCTL_OK || s == DUALCTL_ERR_NOT_ADAPTIVE);
                        assert_eq!(dualctl_controller_reset(c), DUALCTL_OK);
                    }
                }
                assert_eq!(
                    allocations() - before,
                    0,
                    "kind {kind:?}, safety {safety}: the control loop allocated"
                );
                assert_eq!(dualctl_controller_free(&mut c), DUALCTL_OK);
                assert_eq!(dualctl_trajectory_free(&mut tr), DUALCTL_OK);
            }
        }
    }
}
