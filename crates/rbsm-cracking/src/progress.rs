//! Progress from inside a cracking run: the incremental solver ([`crate::incremental`]) reports
//! after every Newton (or secant) iteration and every converged step, the sequentially linear
//! one ([`crate::sequential`]) after every event, to an optional callback in their options
//! ([`ProgressHook`]; none by default, which costs nothing). How often a report is shown is the
//! caller's choice (the `rbsm` command prints at most one line a second).

use std::sync::Arc;

/// What a run reports while it runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Report {
    /// Converged steps (incremental) or events (sequential) so far.
    pub done: usize,
    /// Whether `done` counts sequentially linear events (else incremental steps).
    pub events: bool,
    /// Iterations of the step under way (0 in a report at a converged step or event).
    pub iterations: usize,
    /// The load $P$ of the last converged step or event (N).
    pub load: f64,
    /// The largest load so far (N).
    pub peak_load: f64,
    /// The load factor of the last converged step or event.
    pub load_factor: f64,
    /// The controlled quantity of the last converged step or event.
    pub control: f64,
    /// The dissipated energy of the last converged step or event (N·mm).
    pub dissipated: f64,
    /// An estimate of the fraction of the run done, in $[0, 1]$ ([`fraction_done`]); `None`
    /// before the peak of a run that stops at a fraction of its peak load.
    pub fraction: Option<f64>,
}

/// The fraction of a run done: the controlled quantity over its final value where the run stops
/// there; after the peak of a run that stops once the load has fallen below `stop_fraction` of
/// its peak, how far the load has fallen towards it; otherwise `None`.
pub fn fraction_done(
    control: f64,
    final_value: Option<f64>,
    load: f64,
    peak_load: f64,
    stop_fraction: Option<f64>,
) -> Option<f64> {
    if let Some(v) = final_value
        && v > 0.0
    {
        return Some((control / v).clamp(0.0, 1.0));
    }
    let f = stop_fraction?;
    (peak_load > 0.0 && load < peak_load)
        .then(|| ((peak_load - load) / (peak_load * (1.0 - f))).clamp(0.0, 1.0))
}

/// An optional progress callback of a run's options; the default calls nothing. Two hooks are
/// equal when both are empty or both call the same function.
#[derive(Clone, Default)]
pub struct ProgressHook(Option<Arc<Callback>>);

/// The callback a [`ProgressHook`] holds.
type Callback = dyn Fn(&Report) + Send + Sync;

impl ProgressHook {
    /// A hook calling `f` with every report.
    pub fn new(f: impl Fn(&Report) + Send + Sync + 'static) -> Self {
        Self(Some(Arc::new(f)))
    }

    /// Whether a callback is set.
    pub fn is_set(&self) -> bool {
        self.0.is_some()
    }

    /// Hands `report` to the callback, if any (`report` is only built when there is one).
    pub(crate) fn report(&self, report: impl FnOnce() -> Report) {
        if let Some(f) = &self.0 {
            f(&report());
        }
    }
}

impl std::fmt::Debug for ProgressHook {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(if self.0.is_some() {
            "ProgressHook(set)"
        } else {
            "ProgressHook(none)"
        })
    }
}

impl PartialEq for ProgressHook {
    fn eq(&self, other: &Self) -> bool {
        match (&self.0, &other.0) {
            (None, None) => true,
            (Some(a), Some(b)) => Arc::ptr_eq(a, b),
            _ => false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Mutex;

    #[test]
    fn the_fraction_follows_the_final_value_or_the_fall_after_the_peak() {
        assert_eq!(fraction_done(0.5, Some(2.0), 1.0, 1.0, None), Some(0.25));
        assert_eq!(fraction_done(3.0, Some(2.0), 1.0, 1.0, None), Some(1.0));
        // Before the peak of a run that stops at 1 % of it: unknown.
        assert_eq!(fraction_done(0.5, None, 10.0, 10.0, Some(0.01)), None);
        // Half-way down from the peak to 1 % of it.
        let f = fraction_done(0.5, None, 5.05, 10.0, Some(0.01)).unwrap();
        assert!((f - 0.5).abs() < 1e-12, "{f}");
        assert_eq!(fraction_done(0.5, None, 5.0, 10.0, None), None);
    }

    #[test]
    fn a_hook_sees_every_report_and_the_default_builds_none() {
        let seen = Arc::new(Mutex::new(Vec::new()));
        let s = Arc::clone(&seen);
        let hook = ProgressHook::new(move |r| s.lock().unwrap().push(r.done));
        let report = |done| Report {
            done,
            events: false,
            iterations: 0,
            load: 0.0,
            peak_load: 0.0,
            load_factor: 0.0,
            control: 0.0,
            dissipated: 0.0,
            fraction: None,
        };
        hook.report(|| report(1));
        hook.report(|| report(2));
        assert_eq!(*seen.lock().unwrap(), vec![1, 2]);
        assert_eq!(hook, hook.clone());
        assert_ne!(hook, ProgressHook::default());
        let mut built = false;
        ProgressHook::default().report(|| {
            built = true;
            report(3)
        });
        assert!(!built);
    }
}
