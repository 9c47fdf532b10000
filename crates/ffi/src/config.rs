//! `dualctl_config` and its conversion to and from the study layer's
//! [`Scenario`]: the kinds, the safety presets and the defaults.

use crate::error::{checked, dualctl_status, guarded, read_prefix, write_prefix, SizedStruct};
use dualctl_sim::{ControllerKind, SafetyPreset};
use dualctl_study::{ConfigError, Scenario};
use std::fmt::Write as _;

use dualctl_status::*;

/// The controller kinds of Section IV, then the two baselines of issue 29
/// (values of `dualctl_config.kind`; new kinds are appended, codes never change).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum dualctl_kind {
    /// EKF-based scheme, HCE mode (`ekf-hce`).
    DUALCTL_KIND_EKF_HCE = 0,
    /// EKF-based scheme, cautious mode (`ekf-cau`).
    DUALCTL_KIND_EKF_CAU = 1,
    /// EKF-based scheme, dual mode (`ekf-dua`).
    DUALCTL_KIND_EKF_DUA = 2,
    /// UT-based scheme, HCE mode (`ut-hce`).
    DUALCTL_KIND_UT_HCE = 3,
    /// UT-based scheme, cautious mode (`ut-cau`).
    DUALCTL_KIND_UT_CAU = 4,
    /// UT-based scheme, dual mode (`ut-dua`).
    DUALCTL_KIND_UT_DUA = 5,
    /// Nominally tuned nonadaptive computed torque (`ntna`).
    DUALCTL_KIND_NTNA = 6,
    /// Perfectly tuned nonadaptive computed torque (`ptna`).
    DUALCTL_KIND_PTNA = 7,
    /// Baseline beyond the paper: the Kanayama law plus a wheel-speed PI
    /// loop with viscous feed-forward (`pi`; not adaptive, no estimate).
    DUALCTL_KIND_PI = 8,
    /// Baseline beyond the paper: certainty-equivalence computed torque on
    /// a recursive-least-squares estimate of the physical parameters
    /// (`ce-rls`; adaptive, but it has no MLP estimate to save or restore).
    DUALCTL_KIND_CE_RLS = 9,
}

/// The controller kinds in the order of their `dualctl_kind` values
/// (tested: the order of [`ControllerKind::ALL`]).
const KINDS: [ControllerKind; 10] = ControllerKind::ALL;

/// The protection presets (values of `dualctl_config.safety`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum dualctl_safety {
    /// The paper's algorithms unchanged, only non-finite data handled
    /// (scenario value `paper`).
    DUALCTL_SAFETY_PAPER = 0,
    /// NIS gate, frozen-sensor detection, covariance bounds, gain guard
    /// (for a real loop; scenario value `robust`).
    DUALCTL_SAFETY_ROBUST = 1,
}

/// The safety presets in the order of their `dualctl_safety` values
/// (tested: the order of [`SafetyPreset::ALL`]).
const SAFETIES: [SafetyPreset; 2] = SafetyPreset::ALL;

/// Every controller setting of a scenario's `[controller]` section, plus
/// the robot geometry and the seed of the initial estimate. Each field but
/// `size` and `kind` sets the scenario key named in its comment: its
/// meaning, unit, default and allowed range are that key's (see
/// `dualctl scenario default`, the commented default scenario), and it is
/// validated by the same code as a scenario file (a rejected value is
/// `DUALCTL_ERR_CONFIG`, the last error naming the key, the value and the
/// allowed range). Fill it with `dualctl_config_default` (which needs
/// `size` set first), then change what you need.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct dualctl_config {
    /// `sizeof(dualctl_config)`, set by the caller.
    pub size: usize,
    /// The controller, a `dualctl_kind` (not a scenario key).
    pub kind: u32,
    /// `controller.neurons`.
    pub neurons: u32,
    /// `controller.period`.
    pub period: f64,
    /// `controller.p0`.
    pub p0: f64,
    /// `controller.q_rho`.
    pub q_rho: f64,
    /// `controller.r_eps`.
    pub r_eps: f64,
    /// `controller.q1`.
    pub q1: [f64; 2],
    /// `controller.q2`.
    pub q2: [f64; 2],
    /// `controller.alpha`.
    pub alpha: f64,
    /// `controller.beta`.
    pub beta: f64,
    /// `controller.kappa`.
    pub kappa: f64,
    /// `controller.k1`.
    pub k1: f64,
    /// `controller.k2`.
    pub k2: f64,
    /// `controller.k3`.
    pub k3: f64,
    /// `controller.k_d`.
    pub k_d: f64,
    /// `controller.z0_variance`.
    pub z0_variance: f64,
    /// `controller.z0_mean`.
    pub z0_mean: f64,
    /// `controller.q3_ratio`.
    pub q3_ratio: f64,
    /// `controller.torque_limit`.
    pub torque_limit: f64,
    /// `controller.hold_timeout`.
    pub hold_timeout: f64,
    /// `controller.safety`, a `dualctl_safety`.
    pub safety: u32,
    /// `controller.resync_after`.
    pub resync_after: u32,
    /// `robot.r`.
    pub robot_r: f64,
    /// `robot.b`.
    pub robot_b: f64,
    /// `simulation.seed`: seeds the prior draw ẑ₀, as in a simulated run.
    pub seed: u64,
    /// `controller.blind_stop`.
    pub blind_stop: f64,
    /// `controller.change_threshold`.
    pub change_threshold: f64,
}

/// The scenario a config stands for, and its kind.
pub(crate) fn scenario(cfg: &dualctl_config) -> Result<(ControllerKind, Scenario), ConfigError> {
    let kind = *KINDS.get(cfg.kind as usize).ok_or_else(|| ConfigError {
        key: "kind".into(),
        value: cfg.kind.to_string(),
        allowed: allowed_list(&KINDS.map(|k| k.name())),
    })?;
    let safety = *SAFETIES
        .get(cfg.safety as usize)
        .ok_or_else(|| ConfigError {
            key: "controller.safety".into(),
            value: cfg.safety.to_string(),
            allowed: allowed_list(&SAFETIES.map(|s| s.name())),
        })?;
    let mut sc = Scenario::default();
    set_same_name_keys(&mut sc, cfg);
    sc.controller.neurons = cfg.neurons as usize;
    sc.controller.safety = safety;
    sc.robot.r = cfg.robot_r;
    sc.robot.b = cfg.robot_b;
    sc.simulation.seed = cfg.seed;
    Ok((kind, sc))
}

/// `one of 0 (a), 1 (b), …`: the C values of named options.
fn allowed_list(names: &[&str]) -> String {
    let mut s = String::from("one of ");
    for (i, n) in names.iter().enumerate() {
        if i > 0 {
            s.push_str(", ");
        }
        let _ = write!(s, "{i} ({n})");
    }
    s
}

/// The fields of `dualctl_config` that are the `[controller]` keys of the
/// same name and type, listed once for both directions: generates
/// `set_same_name_keys` (C to scenario, for [`scenario`]) and [`config_of`]
/// (scenario to C), which also convert the other fields.
macro_rules! same_name_keys {
    ($($f:ident),+ $(,)?) => {
        /// Sets the same-name `[controller]` keys of `sc` from `cfg`.
        fn set_same_name_keys(sc: &mut Scenario, cfg: &dualctl_config) {
            let c = &mut sc.controller;
            $(c.$f = cfg.$f;)+
        }

        /// The config of scenario `sc` (its `[controller]`, `robot.r`,
        /// `robot.b`, `simulation.seed`) for controller `kind`.
        pub(crate) fn config_of(kind: ControllerKind, sc: &Scenario) -> dualctl_config {
            let c = &sc.controller;
            dualctl_config {
                size: std::mem::size_of::<dualctl_config>(),
                kind: code(&KINDS, &kind),
                neurons: c.neurons as u32,
                safety: code(&SAFETIES, &c.safety),
                robot_r: sc.robot.r,
                robot_b: sc.robot.b,
                seed: sc.simulation.seed,
                $($f: c.$f,)+
            }
        }
    };
}

same_name_keys!(
    period,
    p0,
    q_rho,
    r_eps,
    q1,
    q2,
    alpha,
    beta,
    kappa,
    k1,
    k2,
    k3,
    k_d,
    z0_variance,
    z0_mean,
    q3_ratio,
    torque_limit,
    hold_timeout,
    resync_after,
    blind_stop,
    change_threshold,
);

/// The C value of `v`, its index in `all` (every kind and preset has one:
/// `KINDS` and `SAFETIES` are the `ALL` lists).
fn code<T: PartialEq>(all: &[T], v: &T) -> u32 {
    all.iter()
        .position(|x| x == v)
        .expect("every kind and preset is in its ALL list") as u32
}

/// Fills `*out` with the defaults: those of `Scenario::default()` (the
/// scenario of `dualctl scenario default`, Section IV-A of the paper), and
/// `kind` `DUALCTL_KIND_UT_DUA`.
/// Set `out->size = sizeof(dualctl_config)` first. A struct of an older
/// header (`size` = `DUALCTL_CONFIG_SIZE_V1`) gets the fields it has and
/// keeps its `size`; nothing past it is written.
///
/// # Safety
/// `out` is NULL or points to a writable `dualctl_config` whose `size`
/// field is initialised.
#[no_mangle]
pub unsafe extern "C" fn dualctl_config_default(out: *mut dualctl_config) -> dualctl_status {
    guarded("dualctl_config_default", || {
        // SAFETY: the caller's contract (NULL or a readable size field).
        let size = match unsafe { checked(out, "out", "dualctl_config_default") } {
            Ok(size) => size,
            Err(s) => return s,
        };
        let cfg = defaults();
        // SAFETY: `out` is non-NULL and, by its size field (checked: this
        // version's or an older one), `size` writable bytes.
        unsafe { write_prefix(out, size, &cfg) };
        DUALCTL_OK
    })
}

/// The defaults of `dualctl_config_default`.
pub(crate) fn defaults() -> dualctl_config {
    config_of(ControllerKind::UtDua, &Scenario::default())
}

/// `sizeof(dualctl_config)` of C ABI 1, whose struct ended at `seed`
/// (`blind_stop` and `change_threshold` were appended in ABI 2): a config
/// of that size is accepted, the two fields taking their defaults.
pub const DUALCTL_CONFIG_SIZE_V1: usize = 208;

impl SizedStruct for dualctl_config {
    const NAME: &'static str = "dualctl_config";
    const SIZES: &'static [usize] = &[DUALCTL_CONFIG_SIZE_V1, std::mem::size_of::<Self>()];
}

/// `*p` as this version's config: an older caller's (a smaller `size`)
/// with the fields it lacks at their defaults.
///
/// # Safety
/// `p` is non-NULL and points to `size` readable bytes, `size` one that
/// [`checked`] accepted for `dualctl_config`.
pub(crate) unsafe fn read_config(p: *const dualctl_config, size: usize) -> dualctl_config {
    // SAFETY: the caller's contract; a config is plain numbers.
    unsafe { read_prefix(p, size, defaults()) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_c_kinds_and_presets_are_the_named_ones_in_order() {
        use dualctl_kind::*;
        let c = [
            DUALCTL_KIND_EKF_HCE,
            DUALCTL_KIND_EKF_CAU,
            DUALCTL_KIND_EKF_DUA,
            DUALCTL_KIND_UT_HCE,
            DUALCTL_KIND_UT_CAU,
            DUALCTL_KIND_UT_DUA,
            DUALCTL_KIND_NTNA,
            DUALCTL_KIND_PTNA,
            DUALCTL_KIND_PI,
            DUALCTL_KIND_CE_RLS,
        ];
        for (i, k) in c.iter().enumerate() {
            assert_eq!(*k as usize, i);
            let name = format!("{k:?}")
                .trim_start_matches("DUALCTL_KIND_")
                .replace('_', "-");
            assert_eq!(KINDS[i].name(), name.to_lowercase());
        }
        assert_eq!(KINDS.len(), ControllerKind::ALL.len());
        assert_eq!(dualctl_safety::DUALCTL_SAFETY_ROBUST as usize, 1);
        assert_eq!(SAFETIES[1].name(), "robust");
        assert_eq!(SAFETIES.len(), SafetyPreset::ALL.len());
    }

    #[test]
    fn the_abi_1_config_ends_at_seed() {
        assert_eq!(
            DUALCTL_CONFIG_SIZE_V1,
            std::mem::offset_of!(dualctl_config, blind_stop)
        );
        assert_eq!(
            DUALCTL_CONFIG_SIZE_V1,
            std::mem::offset_of!(dualctl_config, seed) + std::mem::size_of::<u64>()
        );
        assert!(DUALCTL_CONFIG_SIZE_V1 < std::mem::size_of::<dualctl_config>());
    }

    #[test]
    fn the_default_config_is_the_default_scenario() {
        let cfg = config_of(ControllerKind::UtDua, &Scenario::default());
        let (kind, sc) = scenario(&cfg).unwrap();
        assert_eq!(kind, ControllerKind::UtDua);
        assert_eq!(sc, Scenario::default());
    }
}
