//! The reference sampler: a scenario's `[trajectory]` (the four built-in
//! kinds and a spline through waypoints) as a handle, sampled at any `t`
//! and at `t` and `t + T` for a step, so that a C caller need not compute
//! the reference itself. The trajectory is the simulator's own
//! ([`Scenario::trajectory`], validated by [`Scenario::build`]), so its
//! samples are the Rust trajectory's bit for bit.
//!
//! [`Scenario::trajectory`]: dualctl_study::Scenario::trajectory
//! [`Scenario::build`]: dualctl_study::Scenario::build

use crate::error::{
    checked, config_failed, dualctl_status, fail, guarded, read_prefix, SizedStruct,
};
use crate::step::{dualctl_ref_sample, dualctl_reference};
use dualctl_core::{RefSample, ReferenceTrajectory};
use dualctl_sim::{Trajectory, TrajectoryKind};
use dualctl_study::{ConfigError, Scenario};
use std::fmt::Write as _;

use dualctl_status::*;

/// The reference trajectory kinds (values of
/// `dualctl_trajectory_config.kind`; the scenario's `trajectory.kind`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum dualctl_trajectory_kind {
    /// The demanding default (`demanding`).
    DUALCTL_TRAJECTORY_DEMANDING = 0,
    /// Straight line along x (`line`).
    DUALCTL_TRAJECTORY_LINE = 1,
    /// Circle, counter-clockwise from the origin (`circle`).
    DUALCTL_TRAJECTORY_CIRCLE = 2,
    /// Figure-eight, a Gerono lemniscate (`figure-eight`).
    DUALCTL_TRAJECTORY_FIGURE_EIGHT = 3,
    /// Natural cubic spline through `waypoints` (`waypoints`).
    DUALCTL_TRAJECTORY_WAYPOINTS = 4,
}

/// The trajectory kinds in the order of their C values (tested).
const KINDS: [TrajectoryKind; 5] = TrajectoryKind::ALL;

/// Every key of a scenario's `[trajectory]` section. Each field but `size`,
/// `waypoints` and `waypoints_len` sets the scenario key named in its
/// comment: its meaning, unit, default and allowed range are that key's
/// (`dualctl scenario default`), validated by the same code as a scenario
/// file (a rejected value is `DUALCTL_ERR_CONFIG`, the last error naming the
/// key, the value and the allowed range). Fill it with
/// `dualctl_trajectory_default` (which needs `size` set first), then change
/// what you need.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct dualctl_trajectory_config {
    /// `sizeof(dualctl_trajectory_config)`, set by the caller.
    pub size: usize,
    /// `trajectory.kind`, a `dualctl_trajectory_kind`.
    pub kind: u32,
    /// `trajectory.duration`.
    pub duration: f64,
    /// `trajectory.v0`.
    pub v0: f64,
    /// `trajectory.v_max`.
    pub v_max: f64,
    /// `trajectory.ramp`.
    pub ramp: f64,
    /// `trajectory.speed_period`.
    pub speed_period: f64,
    /// `trajectory.kappa_max`.
    pub kappa_max: f64,
    /// `trajectory.curvature_period`.
    pub curvature_period: f64,
    /// `trajectory.speed`.
    pub speed: f64,
    /// `trajectory.radius`.
    pub radius: f64,
    /// `trajectory.size` (the figure-eight's half width; `size` is the
    /// struct's size).
    pub figure_eight_size: f64,
    /// `trajectory.period`.
    pub period: f64,
    /// `trajectory.waypoints`: `waypoints_len` points of 3 doubles each,
    /// t (s), x (m), y (m), copied by `dualctl_trajectory_new` (read only
    /// when `waypoints_len` is not 0; NULL with `waypoints_len` 0: none).
    pub waypoints: *const f64,
    /// The number of points at `waypoints` (not of doubles).
    pub waypoints_len: usize,
}

impl SizedStruct for dualctl_trajectory_config {
    const NAME: &'static str = "dualctl_trajectory_config";
}

/// A reference trajectory (opaque): built by `dualctl_trajectory_new`,
/// released by `dualctl_trajectory_free`.
pub struct dualctl_trajectory {
    inner: Trajectory,
}

/// `one of 0 (a), 1 (b), …`: the C values of the kinds.
fn allowed_kinds() -> String {
    let mut s = String::from("one of ");
    for (i, k) in KINDS.iter().enumerate() {
        if i > 0 {
            s.push_str(", ");
        }
        let _ = write!(s, "{i} ({})", k.name());
    }
    s
}

/// The C config of the default scenario's `[trajectory]`.
fn defaults() -> dualctl_trajectory_config {
    let t = Scenario::default().trajectory;
    dualctl_trajectory_config {
        size: std::mem::size_of::<dualctl_trajectory_config>(),
        kind: KINDS
            .iter()
            .position(|k| *k == t.kind)
            .expect("every kind is in ALL") as u32,
        duration: t.duration,
        v0: t.v0,
        v_max: t.v_max,
        ramp: t.ramp,
        speed_period: t.speed_period,
        kappa_max: t.kappa_max,
        curvature_period: t.curvature_period,
        speed: t.speed,
        radius: t.radius,
        figure_eight_size: t.size,
        period: t.period,
        waypoints: std::ptr::null(),
        waypoints_len: 0,
    }
}

/// The default scenario with its `[trajectory]` set from `cfg` (waypoints
/// already read).
fn scenario(
    cfg: &dualctl_trajectory_config,
    waypoints: Vec<[f64; 3]>,
) -> Result<Scenario, ConfigError> {
    let kind = *KINDS.get(cfg.kind as usize).ok_or_else(|| ConfigError {
        key: "trajectory.kind".into(),
        value: cfg.kind.to_string(),
        allowed: allowed_kinds(),
    })?;
    let mut sc = Scenario::default();
    let t = &mut sc.trajectory;
    t.kind = kind;
    t.duration = cfg.duration;
    t.v0 = cfg.v0;
    t.v_max = cfg.v_max;
    t.ramp = cfg.ramp;
    t.speed_period = cfg.speed_period;
    t.kappa_max = cfg.kappa_max;
    t.curvature_period = cfg.curvature_period;
    t.speed = cfg.speed;
    t.radius = cfg.radius;
    t.size = cfg.figure_eight_size;
    t.period = cfg.period;
    t.waypoints = waypoints;
    Ok(sc)
}

/// Fills `*out` with the defaults of the default scenario's `[trajectory]`
/// (the demanding trajectory), `waypoints` NULL and `waypoints_len` 0.
/// Set `out->size = sizeof(dualctl_trajectory_config)` first.
///
/// # Safety
/// `out` is NULL or points to a writable `dualctl_trajectory_config` whose
/// `size` field is initialised.
#[no_mangle]
pub unsafe extern "C" fn dualctl_trajectory_default(
    out: *mut dualctl_trajectory_config,
) -> dualctl_status {
    guarded("dualctl_trajectory_default", || {
        // SAFETY: the caller's contract (NULL or a readable size field).
        if let Err(s) = unsafe { checked(out, "out", "dualctl_trajectory_default") } {
            return s;
        }
        // SAFETY: non-NULL and, by its size field, a whole writable struct.
        unsafe { out.write_unaligned(defaults()) };
        DUALCTL_OK
    })
}

/// Builds the trajectory of `*config` into `*out` (a new handle, to be
/// released by `dualctl_trajectory_free`; the waypoints are copied). A
/// rejected setting is `DUALCTL_ERR_CONFIG` with the scenario layer's
/// message (the key, the value and the allowed range), NULL `waypoints`
/// with a non-zero `waypoints_len` `DUALCTL_ERR_NULL`; `*out` is left as
/// it was. Allocates (and integrates the demanding trajectory once): not
/// for a real-time thread.
///
/// # Safety
/// `config` is NULL or points to a readable `dualctl_trajectory_config`
/// (its `size` field at least) whose `waypoints` is NULL or points to
/// `3 * waypoints_len` readable doubles; `out` is NULL or points to a
/// writable pointer.
#[no_mangle]
pub unsafe extern "C" fn dualctl_trajectory_new(
    config: *const dualctl_trajectory_config,
    out: *mut *mut dualctl_trajectory,
) -> dualctl_status {
    const CALL: &str = "dualctl_trajectory_new";
    guarded(CALL, || {
        // SAFETY: the caller's contract.
        let size = match unsafe { checked(config, "config", CALL) } {
            Ok(size) => size,
            Err(s) => return s,
        };
        if out.is_null() {
            return fail(DUALCTL_ERR_NULL, format_args!("{CALL}: out is NULL"));
        }
        // SAFETY: non-NULL, `size` (checked) readable bytes.
        let cfg = unsafe { read_prefix(config, size, defaults()) };
        let n = cfg.waypoints_len;
        let waypoints = if n == 0 {
            Vec::new()
        } else if cfg.waypoints.is_null() {
            return fail(
                DUALCTL_ERR_NULL,
                format_args!("{CALL}: config->waypoints is NULL with waypoints_len = {n}"),
            );
        } else {
            let Some(doubles) = n
                .checked_mul(3)
                .filter(|d| d.checked_mul(8).is_some_and(|b| b <= isize::MAX as usize))
            else {
                return fail(
                    DUALCTL_ERR_ARGUMENT,
                    format_args!("{CALL}: config->waypoints_len = {n}: too large"),
                );
            };
            // SAFETY: non-NULL, and the caller guarantees 3 × waypoints_len
            // readable doubles (their byte count fits an isize).
            let flat = unsafe { std::slice::from_raw_parts(cfg.waypoints, doubles) };
            flat.chunks_exact(3).map(|p| [p[0], p[1], p[2]]).collect()
        };
        let plan = match scenario(&cfg, waypoints).and_then(|sc| sc.build()) {
            Ok(p) => p,
            Err(e) => return config_failed(&e),
        };
        let handle = Box::into_raw(Box::new(dualctl_trajectory {
            inner: plan.trajectory,
        }));
        // SAFETY: `out` is non-NULL and writable by the caller's contract.
        unsafe { out.write_unaligned(handle) };
        DUALCTL_OK
    })
}

/// The trajectory behind `tr`, or the error of a NULL one.
///
/// # Safety
/// `tr` is NULL or a live handle of `dualctl_trajectory_new`.
unsafe fn trajectory<'a>(
    tr: *const dualctl_trajectory,
    call: &str,
) -> Result<&'a Trajectory, dualctl_status> {
    // SAFETY: the caller's contract: NULL or a live handle.
    match unsafe { tr.as_ref() } {
        Some(t) => Ok(&t.inner),
        None => Err(fail(
            DUALCTL_ERR_NULL,
            format_args!("{call}: trajectory is NULL"),
        )),
    }
}

fn c_sample(s: &RefSample) -> dualctl_ref_sample {
    dualctl_ref_sample {
        pose: [s.pose[0], s.pose[1], s.pose[2]],
        v: s.v,
        omega: s.omega,
    }
}

fn finite_time(call: &str, t: f64) -> Result<(), dualctl_status> {
    if t.is_finite() {
        Ok(())
    } else {
        Err(fail(
            DUALCTL_ERR_ARGUMENT,
            format_args!("{call}: t = {t}: must be finite"),
        ))
    }
}

/// The reference at time `t` (s, finite) into `*out`: pose x_r, y_r, φ_r
/// (m, m, rad), v_r (m/s) and ω_r (rad/s), exactly the
/// simulator's sample. Before 0 it is the sample at 0; past the
/// trajectory's duration it continues (module docs of the simulator's
/// trajectories). A non-finite `t` is `DUALCTL_ERR_ARGUMENT`. Allocates
/// nothing, takes no lock, runs in a bounded time: real-time safe. A
/// trajectory is never changed by sampling: several threads may sample the
/// same one at once.
///
/// # Safety
/// `tr` is NULL or a live handle; `out` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn dualctl_trajectory_sample(
    tr: *const dualctl_trajectory,
    t: f64,
    out: *mut dualctl_ref_sample,
) -> dualctl_status {
    const CALL: &str = "dualctl_trajectory_sample";
    // SAFETY: the caller's contract on `tr`.
    let tr = match unsafe { trajectory(tr, CALL) } {
        Ok(t) => t,
        Err(s) => return s,
    };
    if out.is_null() {
        return fail(DUALCTL_ERR_NULL, format_args!("{CALL}: out is NULL"));
    }
    if let Err(s) = finite_time(CALL, t) {
        return s;
    }
    guarded(CALL, || {
        let s = c_sample(&tr.sample(t));
        // SAFETY: non-NULL and writable by the contract.
        unsafe { out.write_unaligned(s) };
        DUALCTL_OK
    })
}

/// The reference of a step at time `t` with control period `period` into
/// `*out`: `out->now` the sample at `t`, `out->next` the sample at
/// `t + period` (Remark III.1), as the simulator forms them; ready for
/// `dualctl_controller_step`. A non-finite `t` or a `period` not finite
/// and positive is `DUALCTL_ERR_ARGUMENT`. Real-time safe, as
/// `dualctl_trajectory_sample`.
///
/// # Safety
/// `tr` is NULL or a live handle; `out` is NULL or points to a writable
/// `dualctl_reference` whose `size` field is initialised.
#[no_mangle]
pub unsafe extern "C" fn dualctl_trajectory_reference(
    tr: *const dualctl_trajectory,
    t: f64,
    period: f64,
    out: *mut dualctl_reference,
) -> dualctl_status {
    const CALL: &str = "dualctl_trajectory_reference";
    // SAFETY: the caller's contract on `tr`.
    let tr = match unsafe { trajectory(tr, CALL) } {
        Ok(t) => t,
        Err(s) => return s,
    };
    // SAFETY: the caller's contract (NULL or a readable size field).
    if let Err(s) = unsafe { checked(out.cast_const(), "out", CALL) } {
        return s;
    }
    if let Err(s) = finite_time(CALL, t) {
        return s;
    }
    if !(period.is_finite() && period > 0.0) {
        return fail(
            DUALCTL_ERR_ARGUMENT,
            format_args!("{CALL}: period = {period}: must be finite and > 0 s"),
        );
    }
    guarded(CALL, || {
        let r = dualctl_reference {
            size: std::mem::size_of::<dualctl_reference>(),
            now: c_sample(&tr.sample(t)),
            next: c_sample(&tr.sample(t + period)),
        };
        // SAFETY: non-NULL, size checked: a whole writable struct.
        unsafe { out.write_unaligned(r) };
        DUALCTL_OK
    })
}

/// The trajectory's duration (s) into `*out`: `trajectory.duration`, or
/// the kind's own when that is 0 (the length of a simulated run on it).
///
/// # Safety
/// `tr` is NULL or a live handle; `out` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn dualctl_trajectory_duration(
    tr: *const dualctl_trajectory,
    out: *mut f64,
) -> dualctl_status {
    const CALL: &str = "dualctl_trajectory_duration";
    // SAFETY: the caller's contract on `tr`.
    let tr = match unsafe { trajectory(tr, CALL) } {
        Ok(t) => t,
        Err(s) => return s,
    };
    if out.is_null() {
        return fail(DUALCTL_ERR_NULL, format_args!("{CALL}: out is NULL"));
    }
    // SAFETY: non-NULL and writable by the contract.
    unsafe { out.write_unaligned(tr.duration()) };
    DUALCTL_OK
}

/// Releases `*handle` and sets it to NULL (`handle` NULL or `*handle`
/// NULL: nothing to do, `DUALCTL_OK`), as `dualctl_controller_free`.
///
/// # Safety
/// `handle` is NULL or points to a pointer that is NULL or a live handle
/// of `dualctl_trajectory_new` not in use by another thread.
#[no_mangle]
pub unsafe extern "C" fn dualctl_trajectory_free(
    handle: *mut *mut dualctl_trajectory,
) -> dualctl_status {
    if handle.is_null() {
        return DUALCTL_OK;
    }
    // SAFETY: non-NULL and readable/writable by the contract.
    let t = unsafe { handle.read_unaligned() };
    if t.is_null() {
        return DUALCTL_OK;
    }
    // SAFETY: by the contract, the pointee is writable.
    unsafe { handle.write_unaligned(std::ptr::null_mut()) };
    guarded("dualctl_trajectory_free", || {
        // SAFETY: `t` came from Box::into_raw in dualctl_trajectory_new and,
        // by the contract, was not freed before.
        drop(unsafe { Box::from_raw(t) });
        DUALCTL_OK
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_c_trajectory_kinds_are_the_named_ones_in_order() {
        use dualctl_trajectory_kind::*;
        let c = [
            DUALCTL_TRAJECTORY_DEMANDING,
            DUALCTL_TRAJECTORY_LINE,
            DUALCTL_TRAJECTORY_CIRCLE,
            DUALCTL_TRAJECTORY_FIGURE_EIGHT,
            DUALCTL_TRAJECTORY_WAYPOINTS,
        ];
        for (i, k) in c.iter().enumerate() {
            assert_eq!(*k as usize, i);
            let name = format!("{k:?}")
                .trim_start_matches("DUALCTL_TRAJECTORY_")
                .replace('_', "-");
            assert_eq!(KINDS[i].name(), name.to_lowercase());
        }
    }

    #[test]
    fn the_default_config_is_the_default_scenarios_trajectory() {
        let sc = scenario(&defaults(), Vec::new()).unwrap();
        assert_eq!(sc, Scenario::default());
    }
}
