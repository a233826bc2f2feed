//! The estimator registry: the one place that says which estimators exist,
//! under which names, whether they run online or offline, which
//! `[estimators.<table>]` holds their parameters, and which named variants
//! (`cascade-b<β>`, `ins-ekf-bias`, `es-ins-no3d`, …) they answer to.
//!
//! The built-in entries are the table [`crate::BUILTINS`] in the crate root,
//! next to the `mod` lines, so that a new built-in estimator is its own
//! module plus one row there (ARCHITECTURE.md, "Adding an estimator").
//! Config, study, sweep and the CLI ask a [`Registry`] (usually
//! [`Registry::builtin`]) instead of matching name strings; a registry takes
//! extra entries ([`Registry::with`]), which is how a test registers an
//! estimator of its own and runs it through config and the driver.

use crate::resolved::ResolvedEstimators;
use crate::EstimatorConfig;

/// When an estimator's estimates come out.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Timing {
    /// One estimate per IMU iteration, from [`crate::Estimator::on_imu`].
    Online,
    /// Everything at [`crate::Estimator::finish`] (a smoother: it looks
    /// ahead, keeps the whole run in memory, and is held to the all-data
    /// floor).
    Offline,
}

/// What a named variant resolves to: `Err` carries the reason a name the
/// variant claims is malformed (e.g. `cascade-bx`).
pub type VariantResult = Result<EstimatorConfig, VariantError>;

/// Resolves the named variants an entry claims: `None` when `name` is not
/// one of them, else what it resolves to from `base`.
pub type VariantFn = fn(name: &str, base: &ResolvedEstimators) -> Option<VariantResult>;

/// Why a name did not resolve.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum VariantError {
    /// No entry and no variant has this name.
    Unknown,
    /// A variant claims the name but its argument is invalid (the message
    /// names the name and the rule, e.g. "`cascade-bx`: β must be …").
    Invalid(String),
}

/// One estimator the registry knows.
#[derive(Debug, Clone, Copy)]
pub struct EstimatorEntry {
    /// Its name in `estimators.run`, `--estimators` and the output files.
    pub name: &'static str,
    /// Online or offline.
    pub timing: Timing,
    /// Whether `estimators.run` lists it when a scenario leaves the key out.
    pub default_run: bool,
    /// The `[estimators.<table>]` its parameters are read from (`ins-rts`
    /// reads `ins-ekf`'s); `None`: it has no parameters of its own.
    pub table: Option<&'static str>,
    /// Its configuration from a scenario's resolved parameters.
    pub config: fn(&ResolvedEstimators) -> EstimatorConfig,
    /// Its named variants, if it has any.
    pub variants: Option<VariantFn>,
    /// The variant names as the "allowed" list of an error spells them
    /// (`"cascade-b<β>"`); empty when it has none.
    pub variants_doc: &'static str,
}

/// A set of estimator entries, in listing order, names unique.
#[derive(Debug, Clone)]
pub struct Registry {
    entries: Vec<EstimatorEntry>,
}

impl Registry {
    /// The built-in estimators ([`crate::BUILTINS`]).
    pub fn builtin() -> Self {
        Self {
            entries: crate::BUILTINS.to_vec(),
        }
    }

    /// This registry with `entry` added at the end.
    ///
    /// # Panics
    /// If an entry of that name exists: two estimators of one name would
    /// make every output file ambiguous.
    pub fn with(mut self, entry: EstimatorEntry) -> Self {
        assert!(
            self.get(entry.name).is_none(),
            "estimator `{}` is registered twice",
            entry.name
        );
        self.entries.push(entry);
        self
    }

    /// Every entry, in listing order.
    pub fn entries(&self) -> &[EstimatorEntry] {
        &self.entries
    }

    /// The entry called `name`.
    pub fn get(&self, name: &str) -> Option<&EstimatorEntry> {
        self.entries.iter().find(|e| e.name == name)
    }

    /// Every entry's name, in listing order.
    pub fn names(&self) -> Vec<&'static str> {
        self.entries.iter().map(|e| e.name).collect()
    }

    /// Whether `name`, an entry or one of the named variants (`ins-rts-bias`
    /// is ins-rts with bias states), is offline. A variant's timing is its
    /// base filter's, whatever the parameters, so the defaults resolve it.
    pub fn is_offline(&self, name: &str) -> bool {
        match self.get(name) {
            Some(e) => e.timing == Timing::Offline,
            None => self
                .resolve(name, &ResolvedEstimators::default())
                .is_ok_and(|c| c.is_offline()),
        }
    }

    /// The configuration of `name` from `base`: an entry's own, else the
    /// external estimator of that name (no variants; see
    /// [`Registry::resolve`]).
    pub fn config(&self, name: &str, base: &ResolvedEstimators) -> Option<EstimatorConfig> {
        match self.get(name) {
            Some(e) => Some((e.config)(base)),
            // Every registry holds the built-ins, so only an external
            // estimator is left to have the name.
            None => base.config(name),
        }
    }

    /// Resolves `name` with its named variants: the first entry whose
    /// variants claim it decides, else [`Registry::config`].
    pub fn resolve(&self, name: &str, base: &ResolvedEstimators) -> VariantResult {
        for e in &self.entries {
            if let Some(r) = e.variants.and_then(|v| v(name, base)) {
                return r;
            }
        }
        self.config(name, base).ok_or(VariantError::Unknown)
    }

    /// The variant spellings of every entry that has variants, in order.
    pub fn variants_doc(&self) -> Vec<&'static str> {
        self.entries
            .iter()
            .map(|e| e.variants_doc)
            .filter(|d| !d.is_empty())
            .collect()
    }
}

/// The dotted scenario key of the cascade's β, the one parameter the
/// studies sweep and calibrate by name (`--set estimators.cascade.beta=…`).
/// A macro so that constants can `concat!` it (`"…beta=1.35"`); the key is
/// written here only.
#[macro_export]
macro_rules! cascade_beta_key {
    () => {
        "estimators.cascade.beta"
    };
}

/// [`cascade_beta_key!`] as a constant.
pub const CASCADE_BETA_KEY: &str = cascade_beta_key!();

#[cfg(any(test, feature = "test-estimator"))]
pub mod testing;
#[cfg(test)]
mod tests;
