//! The controller handle and the calls on it: build, step, reset, the
//! estimate, free.

use crate::config::{dualctl_config, read_config, scenario};
use crate::error::{checked, config_failed, dualctl_status, fail, guarded};
use crate::step::{dualctl_measurement, dualctl_output, dualctl_reference, input, output};
use dualctl_core::Controller as _;
use dualctl_sim::DynController;
use dualctl_study::ConfigError;
use std::panic::{catch_unwind, AssertUnwindSafe};

use dualctl_status::*;

/// A controller (opaque): built by `dualctl_controller_new`, released by
/// `dualctl_controller_free`.
pub struct dualctl_controller {
    inner: DynController,
    /// The initial estimate and covariance (empty for NTNA and PTNA).
    z0: Vec<f64>,
    p0: Vec<f64>,
    /// A panic happened on this handle: its state is unknown.
    poisoned: bool,
}

/// Builds a controller from `*config` into `*out` (a new handle, to be
/// released by `dualctl_controller_free`). A rejected setting is
/// `DUALCTL_ERR_CONFIG` with the scenario layer's message (the key, the
/// value and the allowed range), and `*out` is left as it was. Allocates: not for a real-time thread.
///
/// `config->size` is `sizeof(dualctl_config)`, or the size of an older
/// header's struct (`DUALCTL_CONFIG_SIZE_V1`, ABI 1, which ended at
/// `seed`): then only that many bytes are read and the fields it lacks
/// (`blind_stop`, `change_threshold`) take their defaults, so a program
/// built against the older struct keeps working.
///
/// The adaptive kinds model nothing of the robot but its geometry (`r`,
/// `b`); NTNA models the scenario's nominal robot with that geometry, PTNA
/// the Neurobot of Table I with it.
///
/// # Safety
/// `config` is NULL or points to a readable `dualctl_config` (its `size`
/// field at least); `out` is NULL or points to a writable pointer.
#[no_mangle]
pub unsafe extern "C" fn dualctl_controller_new(
    config: *const dualctl_config,
    out: *mut *mut dualctl_controller,
) -> dualctl_status {
    guarded("dualctl_controller_new", || {
        const CALL: &str = "dualctl_controller_new";
        // SAFETY: the caller's contract.
        let size = match unsafe { checked(config, "config", CALL) } {
            Ok(size) => size,
            Err(s) => return s,
        };
        if out.is_null() {
            return fail(DUALCTL_ERR_NULL, format_args!("{CALL}: out is NULL"));
        }
        // SAFETY: non-NULL and, by its size field (checked), `size`
        // readable bytes of a dualctl_config of this or an older version.
        let cfg = unsafe { read_config(config, size) };
        let (kind, sc) = match scenario(&cfg) {
            Ok(v) => v,
            Err(e) => return config_failed(&e),
        };
        let plan = match sc.build() {
            Ok(p) => p,
            Err(e) => return config_failed(&e),
        };
        let inner =
            match DynController::build_seeded(kind, &plan.settings, &plan.robot, plan.sim().seed) {
                Ok(c) => c,
                Err(e) => return config_failed(&ConfigError::from_core("controller", e)),
            };
        let (z0, p0) = inner
            .estimate()
            .map(|(z, p)| (z.to_vec(), p.to_vec()))
            .unwrap_or_default();
        let handle = Box::into_raw(Box::new(dualctl_controller {
            inner,
            z0,
            p0,
            poisoned: false,
        }));
        // SAFETY: `out` is non-NULL and writable by the caller's contract.
        unsafe { out.write_unaligned(handle) };
        DUALCTL_OK
    })
}

/// The handle behind `c`, or the error of a NULL or poisoned one.
///
/// # Safety
/// `c` is NULL or a live handle of `dualctl_controller_new` not used by
/// another thread during the call.
unsafe fn handle<'a>(
    c: *mut dualctl_controller,
    call: &str,
) -> Result<&'a mut dualctl_controller, dualctl_status> {
    // SAFETY: the caller's contract: NULL or a live, unshared handle.
    let Some(h) = (unsafe { c.as_mut() }) else {
        return Err(fail(
            DUALCTL_ERR_NULL,
            format_args!("{call}: controller is NULL"),
        ));
    };
    if h.poisoned {
        return Err(fail(
            DUALCTL_ERR_INTERNAL,
            format_args!("{call}: this controller had an internal error; free it"),
        ));
    }
    Ok(h)
}

/// One control step at time `t` (s, the sample's timestamp): the measured
/// pose and wheel speeds in, the torque to hold until the next step and the
/// health record out (`*out`, written only on `DUALCTL_OK`). Any numbers
/// are accepted (NaN, infinities, a clock going backwards): the torque is
/// always finite, and `out->update` / `out->flags` say what was rejected.
/// Allocates nothing, takes no lock: real-time safe.
///
/// # Safety
/// `c` is NULL or a live handle not used by another thread during the
/// call; `m`, `r` and `out` are NULL or point to their structs (a readable
/// `size` field at least; `out` writable).
#[no_mangle]
pub unsafe extern "C" fn dualctl_controller_step(
    c: *mut dualctl_controller,
    t: f64,
    m: *const dualctl_measurement,
    r: *const dualctl_reference,
    out: *mut dualctl_output,
) -> dualctl_status {
    const CALL: &str = "dualctl_controller_step";
    // SAFETY (all three): the caller's contract.
    if let Err(s) = unsafe { checked(m, "measurement", CALL) } {
        return s;
    }
    // SAFETY: as above.
    if let Err(s) = unsafe { checked(r, "reference", CALL) } {
        return s;
    }
    // SAFETY: as above.
    if let Err(s) = unsafe { checked(out.cast_const(), "out", CALL) } {
        return s;
    }
    // SAFETY: the caller's contract on `c`.
    let h = match unsafe { handle(c, CALL) } {
        Ok(h) => h,
        Err(s) => return s,
    };
    // SAFETY: non-NULL, sizes checked: whole readable structs of plain
    // numbers (any bit pattern is valid).
    let (m, r) = unsafe { (m.read_unaligned(), r.read_unaligned()) };
    let step = catch_unwind(AssertUnwindSafe(|| h.inner.step_at(t, &input(&m, &r))));
    match step {
        Ok(o) => {
            // SAFETY: non-NULL, size checked, writable by the contract.
            unsafe { out.write_unaligned(output(&o)) };
            DUALCTL_OK
        }
        Err(_) => {
            h.poisoned = true;
            fail(
                DUALCTL_ERR_INTERNAL,
                format_args!(
                    "{CALL}: internal error in dualctl (please report); free this controller"
                ),
            )
        }
    }
}

/// Forgets all history (back to the state just after
/// `dualctl_controller_new`, estimate included): for a restart, e.g. a
/// ros2_control `on_activate`. Real-time safe.
///
/// # Safety
/// `c` is NULL or a live handle not used by another thread during the call.
#[no_mangle]
pub unsafe extern "C" fn dualctl_controller_reset(c: *mut dualctl_controller) -> dualctl_status {
    const CALL: &str = "dualctl_controller_reset";
    // SAFETY: the caller's contract on `c`.
    let h = match unsafe { handle(c, CALL) } {
        Ok(h) => h,
        Err(s) => return s,
    };
    guarded(CALL, || {
        h.inner.reset();
        if !h.z0.is_empty() {
            let _ = h.inner.reset_estimate(&h.z0, &h.p0);
        }
        DUALCTL_OK
    })
}

/// The number N = 5 L + 2 of estimated parameters into `*n` (0 for NTNA
/// and PTNA): the length of ẑ, and P is N × N.
///
/// # Safety
/// `c` is NULL or a live handle not used by another thread during the
/// call; `n` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn dualctl_controller_parameters(
    c: *mut dualctl_controller,
    n: *mut usize,
) -> dualctl_status {
    const CALL: &str = "dualctl_controller_parameters";
    // SAFETY: the caller's contract on `c`.
    let h = match unsafe { handle(c, CALL) } {
        Ok(h) => h,
        Err(s) => return s,
    };
    if n.is_null() {
        return fail(DUALCTL_ERR_NULL, format_args!("{CALL}: n is NULL"));
    }
    // SAFETY: non-NULL and writable by the contract.
    unsafe { n.write_unaligned(h.z0.len()) };
    DUALCTL_OK
}

/// `DUALCTL_ERR_NOT_ADAPTIVE` for `call` on a controller without an MLP
/// estimate (N = 0: NTNA, PTNA and the baselines), one text for both
/// estimate calls.
fn no_estimate(call: &str) -> dualctl_status {
    fail(
        DUALCTL_ERR_NOT_ADAPTIVE,
        format_args!(
            "{call}: NTNA and PTNA have no estimate, nor have the baselines pi and ce-rls (N = 0)"
        ),
    )
}

/// `DUALCTL_ERR_ARGUMENT` unless `z_len = n` and `p_len = n * n`: the
/// lengths of ẑ and P for both estimate calls.
fn check_estimate_lengths(
    call: &str,
    n: usize,
    z_len: usize,
    p_len: usize,
) -> Result<(), dualctl_status> {
    if z_len != n || p_len != n * n {
        return Err(fail(
            DUALCTL_ERR_ARGUMENT,
            format_args!(
                "{call}: z_len = {z_len}, p_len = {p_len}: must be N = {n} and N * N = {}",
                n * n
            ),
        ));
    }
    Ok(())
}

/// Copies the current estimate of an adaptive controller out: ẑ (the MLP
/// weights, N = 5 L + 2 entries) into `z` (`z_len` = N) and its covariance
/// P (N × N) into `p` (`p_len` = N × N), row-major: entry (i, j) at
/// `p[i * N + j]`. P is exactly symmetric (the estimators keep it so), so
/// this is also the column-major layout `dualctl_controller_reset_estimate`
/// reads: saving both at shutdown and passing them to `reset_estimate` in
/// a new controller restores the estimate bit for bit. N is
/// `dualctl_controller_parameters`'. `DUALCTL_ERR_NOT_ADAPTIVE` for NTNA,
/// PTNA and the baselines `pi`, `ce-rls` (they have no MLP estimate),
/// `DUALCTL_ERR_NULL` for a NULL `z` or
/// `p`, `DUALCTL_ERR_ARGUMENT` for a wrong length; nothing is written then.
/// Allocates nothing: real-time safe.
///
/// # Safety
/// `c` is NULL or a live handle not used by another thread during the
/// call; `z` is NULL or points to `z_len` writable doubles, `p` to `p_len`.
#[no_mangle]
pub unsafe extern "C" fn dualctl_controller_estimate(
    c: *mut dualctl_controller,
    z: *mut f64,
    z_len: usize,
    p: *mut f64,
    p_len: usize,
) -> dualctl_status {
    const CALL: &str = "dualctl_controller_estimate";
    // SAFETY: the caller's contract on `c`.
    let h = match unsafe { handle(c, CALL) } {
        Ok(h) => h,
        Err(s) => return s,
    };
    if h.z0.is_empty() {
        return no_estimate(CALL);
    }
    if z.is_null() || p.is_null() {
        let which = if z.is_null() { "z" } else { "p" };
        return fail(DUALCTL_ERR_NULL, format_args!("{CALL}: {which} is NULL"));
    }
    let n = h.z0.len();
    if let Err(s) = check_estimate_lengths(CALL, n, z_len, p_len) {
        return s;
    }
    guarded(CALL, || {
        let Some((ze, pe)) = h.inner.estimate() else {
            return fail(
                DUALCTL_ERR_NOT_ADAPTIVE,
                format_args!("{CALL}: this controller has no estimate"),
            );
        };
        // SAFETY: non-NULL, and the caller guarantees `z_len` = N and
        // `p_len` = N × N writable doubles, distinct from the controller's.
        let (zo, po) = unsafe {
            (
                std::slice::from_raw_parts_mut(z, z_len),
                std::slice::from_raw_parts_mut(p, p_len),
            )
        };
        zo.copy_from_slice(ze);
        // `pe` is column-major: entry (i, j) at pe[j * n + i].
        for i in 0..n {
            for j in 0..n {
                po[i * n + j] = pe[j * n + i];
            }
        }
        DUALCTL_OK
    })
}

/// Resets the estimate of an adaptive controller to ẑ = `z` (`z_len` = N
/// entries) and P = `p` (`p_len` = N × N entries, column-major, symmetric),
/// both finite; with `z` and `p` both NULL, to its initial (ẑ₀, P₀).
/// `DUALCTL_ERR_NOT_ADAPTIVE` for NTNA, PTNA, `pi` and `ce-rls`, `DUALCTL_ERR_ARGUMENT` for
/// a wrong length or a non-finite entry (nothing changed). Real-time safe.
///
/// # Safety
/// `c` is NULL or a live handle not used by another thread during the
/// call; `z` is NULL or points to `z_len` readable doubles, `p` to `p_len`.
#[no_mangle]
pub unsafe extern "C" fn dualctl_controller_reset_estimate(
    c: *mut dualctl_controller,
    z: *const f64,
    z_len: usize,
    p: *const f64,
    p_len: usize,
) -> dualctl_status {
    const CALL: &str = "dualctl_controller_reset_estimate";
    // SAFETY: the caller's contract on `c`.
    let h = match unsafe { handle(c, CALL) } {
        Ok(h) => h,
        Err(s) => return s,
    };
    if h.z0.is_empty() {
        return no_estimate(CALL);
    }
    let (z, p): (&[f64], &[f64]) = match (z.is_null(), p.is_null()) {
        (true, true) => {
            let (z0, p0) = (&h.z0, &h.p0);
            // Borrow the stored prior: the controller is a separate field.
            return guarded(CALL, || match h.inner.reset_estimate(z0, p0) {
                Ok(_) => DUALCTL_OK,
                Err(e) => fail(DUALCTL_ERR_ARGUMENT, format_args!("{CALL}: {e}")),
            });
        }
        (false, false) => {
            if let Err(s) = check_estimate_lengths(CALL, h.z0.len(), z_len, p_len) {
                return s;
            }
            // SAFETY: non-NULL, and the caller guarantees `z_len` and
            // `p_len` readable doubles (checked equal to N and N × N).
            unsafe {
                (
                    std::slice::from_raw_parts(z, z_len),
                    std::slice::from_raw_parts(p, p_len),
                )
            }
        }
        _ => {
            return fail(
                DUALCTL_ERR_NULL,
                format_args!(
                    "{CALL}: z and p must be both NULL (the initial estimate) or both given"
                ),
            )
        }
    };
    for (name, v) in [("z", z), ("p", p)] {
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            return fail(
                DUALCTL_ERR_ARGUMENT,
                format_args!("{CALL}: {name}[{i}] = {}: must be finite", v[i]),
            );
        }
    }
    guarded(CALL, || match h.inner.reset_estimate(z, p) {
        Ok(_) => DUALCTL_OK,
        Err(e) => fail(DUALCTL_ERR_ARGUMENT, format_args!("{CALL}: {e}")),
    })
}

/// Releases `*handle` and sets it to NULL, so that a second call on the
/// same variable does nothing (`handle` NULL or `*handle` NULL: nothing to
/// do, `DUALCTL_OK`). Freeing another copy of a freed pointer is undefined
/// behaviour, as with `free()`: keep one owner (the C++ wrapper does).
///
/// # Safety
/// `handle` is NULL or points to a pointer that is NULL or a live handle
/// of `dualctl_controller_new` not in use by another thread.
#[no_mangle]
pub unsafe extern "C" fn dualctl_controller_free(
    handle: *mut *mut dualctl_controller,
) -> dualctl_status {
    if handle.is_null() {
        return DUALCTL_OK;
    }
    // SAFETY: non-NULL and readable/writable by the contract.
    let c = unsafe { handle.read_unaligned() };
    if c.is_null() {
        return DUALCTL_OK;
    }
    // SAFETY: by the contract, the pointee is writable.
    unsafe { handle.write_unaligned(std::ptr::null_mut()) };
    guarded("dualctl_controller_free", || {
        // SAFETY: `c` came from Box::into_raw in dualctl_controller_new and,
        // by the contract, was not freed before.
        drop(unsafe { Box::from_raw(c) });
        DUALCTL_OK
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::dualctl_last_error;
    use dualctl_sim::ControllerKind;
    use dualctl_study::Scenario;
    use std::ffi::c_char;

    fn message() -> String {
        let mut buf = [0 as c_char; 256];
        // SAFETY: 256 writable bytes.
        unsafe { dualctl_last_error(buf.as_mut_ptr(), buf.len()) };
        // SAFETY: NUL-terminated by dualctl_last_error.
        let s = unsafe { std::ffi::CStr::from_ptr(buf.as_ptr()) };
        s.to_str().unwrap().to_string()
    }

    /// A panic inside an entry point is an error code with its message,
    /// and the handle it happened on refuses every later call.
    #[test]
    fn a_panic_is_an_internal_error_and_poisons_the_handle() {
        let s = guarded("dualctl_test", || panic!("boom"));
        assert_eq!(s, DUALCTL_ERR_INTERNAL);
        assert_eq!(
            message(),
            "dualctl_test: internal error in dualctl (please report): boom"
        );
        let plan = Scenario::default().build().unwrap();
        let inner = DynController::build_seeded(
            ControllerKind::UtDua,
            &plan.settings,
            &plan.robot,
            plan.sim().seed,
        )
        .unwrap();
        let mut h = Box::into_raw(Box::new(dualctl_controller {
            inner,
            z0: vec![0.0; 27],
            p0: vec![0.0; 27 * 27],
            poisoned: true,
        }));
        // SAFETY: all-zero structs of plain numbers, sizes set; `h` is live.
        unsafe {
            let mut m: dualctl_measurement = std::mem::zeroed();
            m.size = std::mem::size_of::<dualctl_measurement>();
            let mut r: dualctl_reference = std::mem::zeroed();
            r.size = std::mem::size_of::<dualctl_reference>();
            let mut o: dualctl_output = std::mem::zeroed();
            o.size = std::mem::size_of::<dualctl_output>();
            assert_eq!(
                dualctl_controller_step(h, 0.0, &m, &r, &mut o),
                DUALCTL_ERR_INTERNAL
            );
            assert_eq!(
                message(),
                "dualctl_controller_step: this controller had an internal error; free it"
            );
            assert_eq!(dualctl_controller_reset(h), DUALCTL_ERR_INTERNAL);
            assert_eq!(
                dualctl_controller_reset_estimate(h, std::ptr::null(), 0, std::ptr::null(), 0),
                DUALCTL_ERR_INTERNAL
            );
            assert_eq!(dualctl_controller_free(&mut h), DUALCTL_OK);
        }
        assert!(h.is_null());
    }
}
