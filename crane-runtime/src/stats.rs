//! Law-neutral statistics: every controller and estimator reports what it counted through
//! [`LawStats`], so that the closed loop, the reports and `Box<dyn Controller>` handle any law
//! without knowing its type. A law keeps its statistics as a type of its own (the H-infinity
//! law's [`HinfStats`](crate::control::HinfStats), the fixed-gain LQR's
//! [`FixedGainStats`](crate::control::FixedGainStats), the H-infinity filter's
//! [`FilterStats`](crate::estimate::FilterStats)); code that knows the law downcasts with
//! [`LawStats::as_any`], code that does not lists the values with [`LawStats::visit`].

use core::any::Any;
use core::fmt;

/// One named value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StatValue {
    /// A count (steps, solves, refused measurements).
    Count(usize),
    /// A real of order one (a mean number of iterations, a level), printed with two decimals.
    Real(f64),
    /// A small real (a residual, a relative error), printed in scientific notation.
    Residual(f64),
}

impl StatValue {
    /// The value as a real.
    pub fn as_f64(self) -> f64 {
        match self {
            StatValue::Count(n) => n as f64,
            StatValue::Real(v) | StatValue::Residual(v) => v,
        }
    }

    /// The count, if the value is one.
    pub fn as_count(self) -> Option<usize> {
        match self {
            StatValue::Count(n) => Some(n),
            _ => None,
        }
    }
}

impl fmt::Display for StatValue {
    /// Counts as integers, [`StatValue::Real`] with two decimals, [`StatValue::Residual`] as
    /// `1.23e-9`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StatValue::Count(n) => write!(f, "{n}"),
            StatValue::Real(v) => write!(f, "{v:.2}"),
            StatValue::Residual(v) => write!(f, "{v:.2e}"),
        }
    }
}

/// One named value of a law's statistics, with how reports show it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stat {
    /// The key, `snake_case` (the key of a run's summary JSON), e.g. `riccati_solves`.
    pub key: &'static str,
    /// The column label in tables, e.g. `solves`.
    pub label: &'static str,
    /// The value.
    pub value: StatValue,
    /// True for the headline values a one-line run summary reports (the summary JSON); every
    /// value is in the tables.
    pub headline: bool,
}

/// The statistics a controller or estimator kept since its last reset.
pub trait LawStats: fmt::Debug {
    /// The caption of a table of them, e.g. `Riccati statistics (one solve per sampling
    /// instant)`.
    fn title(&self) -> &'static str;
    /// Calls `f` with every named value, always in the same order.
    fn visit(&self, f: &mut dyn FnMut(Stat));
    /// The law's own type, to downcast to.
    fn as_any(&self) -> &dyn Any;
}

/// The statistics of a part that keeps none.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct NoStats;

impl LawStats for NoStats {
    fn title(&self) -> &'static str {
        "statistics"
    }
    fn visit(&self, _f: &mut dyn FnMut(Stat)) {}
    fn as_any(&self) -> &dyn Any {
        self
    }
}

/// A snapshot of a [`LawStats`]: its title and values, owned (what a trajectory keeps of the
/// parts that made it).
#[cfg(feature = "alloc")]
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StatsRecord {
    /// [`LawStats::title`].
    pub title: &'static str,
    /// The values in [`LawStats::visit`] order.
    pub values: alloc::vec::Vec<Stat>,
}

#[cfg(feature = "alloc")]
impl StatsRecord {
    /// The values of `stats` now.
    pub fn of(stats: &dyn LawStats) -> Self {
        let mut values = alloc::vec::Vec::new();
        stats.visit(&mut |s| values.push(s));
        StatsRecord {
            title: stats.title(),
            values,
        }
    }

    /// The value named `key`, if the law has one.
    pub fn get(&self, key: &str) -> Option<StatValue> {
        self.values.iter().find(|s| s.key == key).map(|s| s.value)
    }

    /// The count named `key`, if the law has one.
    pub fn count(&self, key: &str) -> Option<usize> {
        self.get(key).and_then(StatValue::as_count)
    }

    /// Sets the value named `key` (appended with `key` as its label if absent): for tests
    /// and tools that make records by hand.
    pub fn set(&mut self, key: &'static str, value: StatValue, headline: bool) {
        match self.values.iter_mut().find(|s| s.key == key) {
            Some(s) => s.value = value,
            None => self.values.push(Stat {
                key,
                label: key,
                value,
                headline,
            }),
        }
    }
}
