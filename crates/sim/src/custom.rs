//! Bring your own controller (issue 29): a controller defined outside
//! dualctl, registered by name, run in a Monte Carlo study beside the
//! eight built-in kinds with common random numbers.
//!
//! A [`ControllerFactory`] has a name and builds one controller per run
//! from the run's [`TrialContext`]: the trial's robot (the plant the run
//! simulates), the nominal model, the controller settings, the period, the
//! trial's seed and its prior draw `ẑ₀`. Every trial runs the eight
//! built-ins, then each registered controller, on the same robot, the same
//! noise sequence (the trial's seed), the same sampled reference and the
//! same `ẑ₀`; a custom run is checked like a built-in one (a non-finite
//! torque makes the plant state non-finite: the run has *diverged*).
//!
//! A run's controller is a [`ControllerId`]: a built-in
//! [`ControllerKind`] or a registered name. Its [`label`](ControllerId::label)
//! is what `costs.csv`'s `controller` column holds (the built-ins' labels
//! unchanged); rows sort by trial, then the built-ins in their order, then
//! the custom names in byte order.
//!
//! ```
//! use dualctl_core::{Controller, StepInput, StepOutput};
//! use dualctl_sim::custom::{ControllerFactory, TrialContext};
//! use dualctl_sim::{AnyController, ControllerKind};
//!
//! /// UT-DUA under another name: its costs equal the built-in column.
//! struct MyUtDua;
//! impl ControllerFactory for MyUtDua {
//!     fn name(&self) -> &str {
//!         "my-ut-dua"
//!     }
//!     fn build(&self, t: &TrialContext) -> Box<dyn Controller + Send> {
//!         let z0 = dualctl_core::math::ParamVec::<27>::from_column_slice(t.z0);
//!         Box::new(
//!             AnyController::<5, 27>::build(ControllerKind::UtDua, t.settings, t.robot, z0)
//!                 .unwrap(),
//!         )
//!     }
//! }
//! ```

use crate::controllers::{ControllerKind, ControllerSettings};
use dualctl_core::{Controller, Robot};
use std::collections::BTreeSet;
use std::fmt;
use std::sync::{Arc, Mutex};

/// What a [`ControllerFactory`] builds a run's controller from: one trial
/// of a Monte Carlo study (the same for every controller of the trial), or
/// one seed of a Section IV-B experiment ([`crate::experiment`]: `trial`
/// and `seed` are the seed, `robot` the realistic plant's true robot).
#[derive(Debug, Clone, Copy)]
pub struct TrialContext<'a> {
    /// The trial's index.
    pub trial: u64,
    /// The trial's seed ([`trial_seed`](crate::rng::trial_seed) of the
    /// study's seed and the index): the seed of its noise sequence and of
    /// its `ẑ₀`.
    pub seed: u64,
    /// The trial's robot: the plant the run simulates (load and friction
    /// drawn for this trial). A controller that may only *measure* the
    /// geometry should read `robot.params.r` and `robot.params.b` (as the
    /// built-in kinematic law does) and model the rest from `nominal`.
    pub robot: &'a Robot,
    /// The nominal model (NTNA's, `settings.nominal`).
    pub nominal: &'a Robot,
    /// The study's controller settings (gains, estimator, `ẑ₀` prior, …).
    pub settings: &'a ControllerSettings,
    /// The control period `T` (s).
    pub period: f64,
    /// The trial's prior draw `ẑ₀` (`N = 5 L + 2` entries,
    /// `L = settings.neurons`): the built-in adaptive controllers' initial
    /// estimate.
    pub z0: &'a [f64],
}

/// A controller brought from outside dualctl: its name and how to build
/// it for one run. Called from the study's worker threads, once per trial
/// (each run gets a fresh controller, so runs share no state).
///
/// A `reset` fault redraws the built-in adaptive controllers' estimate; a
/// custom controller is not touched by it (dualctl knows no estimate of
/// it). Every other fault reaches it as it reaches the eight.
pub trait ControllerFactory: Send + Sync {
    /// The name: the `controller` column of `costs.csv`, its row of
    /// Table II. Not empty, no comma, no line break, not a built-in's name
    /// or label in any case ([`check_name`]).
    fn name(&self) -> &str;
    /// The controller of one run.
    fn build(&self, trial: &TrialContext<'_>) -> Box<dyn Controller + Send>;
}

/// A name that cannot be a custom controller's, with why.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NameError {
    /// The name.
    pub name: String,
    /// Why not.
    pub why: &'static str,
}

impl fmt::Display for NameError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "controller name {:?}: {}", self.name, self.why)
    }
}

impl std::error::Error for NameError {}

/// Checks a custom controller's name: not empty, at most 64 bytes, no
/// comma, quote, slash or control character and no leading dot (it is a
/// CSV field, a table row and part of a file name), no leading or trailing
/// space, and not a built-in kind's name or label in any case (`ut-dua`,
/// `UT-DUA`, `Ut-Dua` are UT-DUA's).
pub fn check_name(name: &str) -> Result<(), NameError> {
    let err = |why| {
        Err(NameError {
            name: name.to_string(),
            why,
        })
    };
    if name.is_empty() {
        return err("empty");
    }
    if name.len() > 64 {
        return err("longer than 64 bytes");
    }
    if name.contains([',', '"', '/', '\\']) || name.chars().any(char::is_control) {
        return err("holds a comma, a quote, a slash or a control character");
    }
    if name.starts_with('.') {
        return err("starts with a dot");
    }
    if name.trim() != name {
        return err("starts or ends with a space");
    }
    if ControllerKind::ALL
        .iter()
        .any(|k| k.name().eq_ignore_ascii_case(name) || k.label().eq_ignore_ascii_case(name))
    {
        return err("is a built-in controller's name");
    }
    Ok(())
}

/// The names seen in this process, each stored once for the process's
/// life, so that a [`ControllerId`] is `Copy` (as the built-in kinds are)
/// and a `CostRow` stays a plain value. A process holds a handful of
/// names (those registered, those read from files), each at most 64 bytes.
static NAMES: Mutex<BTreeSet<&'static str>> = Mutex::new(BTreeSet::new());

fn intern(name: &str) -> &'static str {
    let mut names = NAMES
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    if let Some(n) = names.get(name) {
        return n;
    }
    let n: &'static str = Box::leak(name.to_owned().into_boxed_str());
    names.insert(n);
    n
}

/// The controller of a run: a built-in kind or a registered name.
///
/// Ordered built-ins first (in [`ControllerKind`]'s order), then custom
/// names in byte order; compares equal to a [`ControllerKind`] when it is
/// that kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ControllerId {
    /// One of the built-in kinds.
    Builtin(ControllerKind),
    /// A registered controller, by name ([`check_name`]ed).
    Custom(&'static str),
}

impl ControllerId {
    /// The custom controller `name`, checked ([`check_name`]).
    pub fn custom(name: &str) -> Result<Self, NameError> {
        check_name(name)?;
        Ok(Self::Custom(intern(name)))
    }

    /// The label: a built-in's paper name (`UT-DUA`), a custom
    /// controller's name as registered.
    #[must_use]
    pub fn label(&self) -> &'static str {
        match self {
            Self::Builtin(k) => k.label(),
            Self::Custom(n) => n,
        }
    }

    /// The controller a `costs.csv` label names: a built-in's label, or
    /// else a custom name (`None` if it cannot be one).
    #[must_use]
    pub fn from_label(label: &str) -> Option<Self> {
        match ControllerKind::from_label(label) {
            Some(k) => Some(Self::Builtin(k)),
            None => Self::custom(label).ok(),
        }
    }

    /// The built-in kind, if it is one.
    #[must_use]
    pub fn builtin(&self) -> Option<ControllerKind> {
        match self {
            Self::Builtin(k) => Some(*k),
            Self::Custom(_) => None,
        }
    }

    /// Whether it is one of the six adaptive built-ins (a custom
    /// controller is not: it has no row in Table II's tests).
    #[must_use]
    pub fn is_adaptive(&self) -> bool {
        self.builtin().is_some_and(|k| k.is_adaptive())
    }
}

impl From<ControllerKind> for ControllerId {
    fn from(k: ControllerKind) -> Self {
        Self::Builtin(k)
    }
}

impl PartialEq<ControllerKind> for ControllerId {
    fn eq(&self, other: &ControllerKind) -> bool {
        *self == Self::Builtin(*other)
    }
}

impl PartialEq<ControllerId> for ControllerKind {
    fn eq(&self, other: &ControllerId) -> bool {
        other == self
    }
}

impl fmt::Display for ControllerId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.label())
    }
}

/// The controllers registered for a study, in registration order (run in
/// that order after the eight; their rows sort by name).
#[derive(Clone, Default)]
pub struct CustomControllers {
    list: Vec<(ControllerId, Arc<dyn ControllerFactory>)>,
}

impl fmt::Debug for CustomControllers {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_list()
            .entries(self.list.iter().map(|(id, _)| id.label()))
            .finish()
    }
}

impl CustomControllers {
    /// None registered: the paper's eight alone.
    #[must_use]
    pub const fn new() -> Self {
        Self { list: Vec::new() }
    }

    /// Registers `factory` under its name: an error for a name
    /// [`check_name`] refuses or one registered already, in any case
    /// (`ok` and `OK` would name one `timeseries-ok.csv` on a
    /// case-insensitive file system, as the built-ins' names are refused in
    /// any case).
    pub fn register(&mut self, factory: Arc<dyn ControllerFactory>) -> Result<(), NameError> {
        let id = ControllerId::custom(factory.name())?;
        if self
            .list
            .iter()
            .any(|(i, _)| i.label().eq_ignore_ascii_case(id.label()))
        {
            return Err(NameError {
                name: factory.name().to_string(),
                why: "is registered twice (names are compared in any case)",
            });
        }
        self.list.push((id, factory));
        Ok(())
    }

    /// [`register`](Self::register), by value.
    pub fn with(mut self, factory: impl ControllerFactory + 'static) -> Result<Self, NameError> {
        self.register(Arc::new(factory))?;
        Ok(self)
    }

    /// Whether none is registered.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.list.is_empty()
    }

    /// The registered controllers, in registration order.
    pub fn iter(&self) -> impl Iterator<Item = (ControllerId, &Arc<dyn ControllerFactory>)> {
        self.list.iter().map(|(id, f)| (*id, f))
    }

    /// Their names, sorted (as their rows are).
    #[must_use]
    pub fn names(&self) -> Vec<&'static str> {
        let mut v: Vec<&'static str> = self.list.iter().map(|(id, _)| id.label()).collect();
        v.sort_unstable();
        v
    }

    /// Every controller of a trial: the paper's eight, the `baselines`
    /// (`montecarlo.baselines`), then these, sorted as a trial's rows are.
    #[must_use]
    pub fn roster(&self, baselines: &[ControllerKind]) -> Vec<ControllerId> {
        let mut v: Vec<ControllerId> = ControllerKind::PAPER.iter().map(|&k| k.into()).collect();
        v.extend(baselines.iter().map(|&k| ControllerId::from(k)));
        v.extend(self.list.iter().map(|(id, _)| *id));
        v.sort_unstable();
        v
    }
}

/// Whether `ids` (one trial's rows' controllers) hold each controller of
/// `roster` exactly once and nothing else.
#[must_use]
pub fn is_whole_trial(
    ids: impl IntoIterator<Item = ControllerId>,
    roster: &[ControllerId],
) -> bool {
    let mut ids: Vec<ControllerId> = ids.into_iter().collect();
    ids.sort_unstable();
    ids == roster
}

/// The roster of rows read from a file: the paper's eight and every other
/// controller the rows hold (baselines, custom names), sorted.
#[must_use]
pub fn roster_of(ids: impl IntoIterator<Item = ControllerId>) -> Vec<ControllerId> {
    let mut set: BTreeSet<ControllerId> = ControllerKind::PAPER.iter().map(|&k| k.into()).collect();
    set.extend(ids);
    set.into_iter().collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_checked_and_ordered_after_the_builtins() {
        for bad in [
            "", "a,b", "UT-DUA", "ut-dua", "Ptna", " x", "a\nb", "q\"", "a/b", ".x",
        ] {
            assert!(ControllerId::custom(bad).is_err(), "{bad:?}");
        }
        let e = ControllerId::custom("ntna").unwrap_err();
        assert_eq!(
            e.to_string(),
            "controller name \"ntna\": is a built-in controller's name"
        );
        let a = ControllerId::custom("mine").unwrap();
        assert_eq!(a.label(), "mine");
        assert_eq!(ControllerId::from_label("mine"), Some(a));
        assert_eq!(
            ControllerId::from_label("UT-DUA"),
            Some(ControllerKind::UtDua.into())
        );
        assert!(ControllerId::Builtin(ControllerKind::Ptna) < a);
        assert!(ControllerId::custom("a").unwrap() < ControllerId::custom("b").unwrap());
        assert_eq!(
            ControllerId::from(ControllerKind::EkfHce),
            ControllerKind::EkfHce
        );
        assert!(!a.is_adaptive());
        let r = roster_of([a, ControllerKind::UtDua.into()]);
        assert_eq!(r.len(), ControllerKind::PAPER.len() + 1);
        assert!(is_whole_trial(r.iter().rev().copied(), &r));
        assert!(!is_whole_trial(r[1..].iter().copied(), &r));
    }
}
