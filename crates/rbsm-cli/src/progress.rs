//! Progress on stderr for runs that take more than a second: a run that finishes quickly prints
//! nothing; in a longer one, every phase still running a quarter of a second after it started
//! (and once the run is a second old) is named, with its duration when it ends. Short phases stay
//! silent, so the lines name where the time goes.
//!
//! [`Progress::with_sink`] hands every line to a function instead, at once and without the
//! quiet periods (the Python module's progress callback).
//!
//! Inside a cracking run, [`Progress::solver_hook`] turns the solver's reports
//! ([`rbsm_cracking::progress`]) into lines at most once a second ([`PROGRESS_INTERVAL`]): the
//! steps or events so far and how many a second, the iterations of the step under way, the
//! load and its peak, the dissipated energy and, once the run can tell, an estimate of the
//! seconds left. Nothing is printed under `--quiet`.

use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use rbsm_cracking::progress::{ProgressHook, Report};

/// How long a run stays quiet.
const QUIET: Duration = Duration::from_secs(1);
/// The shortest interval between two progress lines of a cracking run.
pub const PROGRESS_INTERVAL: Duration = Duration::from_secs(1);
/// An environment variable that overrides [`PROGRESS_INTERVAL`] and the quiet second, in
/// seconds (`0` prints every report: the tests).
pub const PROGRESS_INTERVAL_ENV: &str = "RBSM_PROGRESS_INTERVAL";
/// How long a phase runs before it is named.
const PHASE_QUIET: Duration = Duration::from_millis(250);

#[derive(Debug)]
struct State {
    start: Instant,
    phase: Option<(String, Instant)>,
    announced: bool,
    stop: bool,
}

#[derive(Debug)]
struct Shared {
    state: Mutex<State>,
    wake: Condvar,
}

/// Where [`Progress::with_sink`] sends its lines.
pub type Sink = Arc<dyn Fn(&str) + Send + Sync>;

/// The progress reporter of one command.
pub struct Progress {
    shared: Arc<Shared>,
    ticker: Option<JoinHandle<()>>,
    sink: Option<Sink>,
}

impl std::fmt::Debug for Progress {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Progress")
            .field("shared", &self.shared)
            .field("ticker", &self.ticker)
            .field("sink", &self.sink.is_some())
            .finish()
    }
}

fn lock(shared: &Shared) -> std::sync::MutexGuard<'_, State> {
    // A panic while holding the lock only ever happens inside `eprintln!`; the state is still
    // consistent, so carry on with it.
    shared.state.lock().unwrap_or_else(|p| p.into_inner())
}

impl Progress {
    /// A reporter; `enabled = false` prints nothing (`--quiet`).
    pub fn new(enabled: bool) -> Self {
        let shared = Arc::new(Shared {
            state: Mutex::new(State {
                start: Instant::now(),
                phase: None,
                announced: false,
                stop: false,
            }),
            wake: Condvar::new(),
        });
        let ticker = enabled.then(|| {
            let shared = Arc::clone(&shared);
            std::thread::spawn(move || {
                let mut st = lock(&shared);
                while !st.stop {
                    if !st.announced
                        && st.start.elapsed() >= QUIET
                        && let Some((name, t)) = &st.phase
                        && t.elapsed() >= PHASE_QUIET
                    {
                        eprintln!(
                            "rbsm [{:7.1} s] {name} ...",
                            st.start.elapsed().as_secs_f64()
                        );
                        st.announced = true;
                    }
                    st = shared
                        .wake
                        .wait_timeout(st, Duration::from_millis(100))
                        .unwrap_or_else(|p| p.into_inner())
                        .0;
                }
            })
        });
        Self {
            shared,
            ticker,
            sink: None,
        }
    }

    /// A reporter that calls `sink` with every line at once: `<phase> ...` when a phase starts,
    /// `<phase> done in <s> s` when it ends, and each note (the steps of an incremental run).
    pub fn with_sink(sink: Sink) -> Self {
        let mut p = Self::new(false);
        p.sink = Some(sink);
        p
    }

    /// Starts a phase (ending the previous one).
    pub fn begin(&self, phase: &str) {
        self.end();
        let mut st = lock(&self.shared);
        st.phase = Some((phase.to_owned(), Instant::now()));
        st.announced = false;
        drop(st);
        self.shared.wake.notify_all();
        if let Some(sink) = &self.sink {
            sink(&format!("{phase} ..."));
        }
    }

    /// Ends the current phase; returns its seconds (0 if none).
    pub fn end(&self) -> f64 {
        let mut st = lock(&self.shared);
        let Some((name, t)) = st.phase.take() else {
            return 0.0;
        };
        let secs = t.elapsed().as_secs_f64();
        if let Some(sink) = &self.sink {
            drop(st);
            sink(&format!("{name} done in {secs:.2} s"));
            return secs;
        }
        if st.announced {
            eprintln!(
                "rbsm [{:7.1} s] {name} done in {secs:.2} s",
                st.start.elapsed().as_secs_f64()
            );
        }
        st.announced = false;
        secs
    }

    /// Prints a line if the run has already been reported on (it is older than a second).
    pub fn note(&self, line: &str) {
        if let Some(sink) = &self.sink {
            sink(line);
            return;
        }
        let st = lock(&self.shared);
        if self.ticker.is_some() && st.start.elapsed() >= QUIET {
            eprintln!("rbsm [{:7.1} s] {line}", st.start.elapsed().as_secs_f64());
        }
    }

    /// Hands a line to the sink of [`Progress::with_sink`] (the steps of a cracking run, one
    /// by one); on stderr the rate-limited lines of [`Progress::solver_hook`] stand for them.
    pub fn step_note(&self, line: &str) {
        if let Some(sink) = &self.sink {
            sink(line);
        }
    }

    /// Seconds since the reporter was made.
    pub fn elapsed(&self) -> f64 {
        lock(&self.shared).start.elapsed().as_secs_f64()
    }

    /// The progress callback of a cracking run of kinematics `id` (see the module docs); an
    /// empty hook where this reporter prints nothing.
    pub fn solver_hook(&self, id: &str) -> ProgressHook {
        if self.ticker.is_none() && self.sink.is_none() {
            return ProgressHook::default();
        }
        let interval = std::env::var(PROGRESS_INTERVAL_ENV)
            .ok()
            .and_then(|v| v.parse::<f64>().ok())
            .filter(|v| v.is_finite() && *v >= 0.0)
            .map_or(PROGRESS_INTERVAL, Duration::from_secs_f64);
        let shared = Arc::clone(&self.shared);
        let sink = self.sink.clone();
        let id = id.to_owned();
        let rate = Mutex::new(Rate::new());
        ProgressHook::new(move |r: &Report| {
            let mut rate = rate.lock().unwrap_or_else(|p| p.into_inner());
            let now = Instant::now();
            let Some(line) = rate.line(&id, r, now, interval) else {
                return;
            };
            if let Some(sink) = &sink {
                sink(&line);
            } else {
                let st = lock(&shared);
                if st.start.elapsed() >= interval.min(QUIET) {
                    eprintln!("rbsm [{:7.1} s] {line}", st.start.elapsed().as_secs_f64());
                }
            }
        })
    }
}

/// The rate limit and the estimates of one run's progress lines.
#[derive(Debug)]
struct Rate {
    start: Instant,
    last: Option<Instant>,
    /// When the run first gave a fraction done, and that fraction.
    first_fraction: Option<(Instant, f64)>,
}

impl Rate {
    fn new() -> Self {
        Self {
            start: Instant::now(),
            last: None,
            first_fraction: None,
        }
    }

    /// The line for `r` at `now`, or `None` within `interval` of the last one.
    fn line(&mut self, id: &str, r: &Report, now: Instant, interval: Duration) -> Option<String> {
        if let Some(f) = r.fraction
            && self.first_fraction.is_none()
        {
            self.first_fraction = Some((now, f));
        }
        let since_start = now.duration_since(self.start);
        if since_start < interval || self.last.is_some_and(|t| now.duration_since(t) < interval) {
            return None;
        }
        self.last = Some(now);
        let unit = if r.events { "events" } else { "steps" };
        let secs = since_start.as_secs_f64().max(1e-9);
        let mut line = format!("{id}: {} {unit} ({:.2}/s)", r.done, r.done as f64 / secs);
        if r.iterations > 0 {
            line.push_str(&format!(
                ", step {} at iteration {}",
                r.done + 1,
                r.iterations
            ));
        }
        line.push_str(&format!(
            ", P = {:.4e} N (peak {:.4e}), D = {:.4e} N·mm",
            r.load, r.peak_load, r.dissipated
        ));
        line.push_str(&match (r.fraction, self.first_fraction) {
            (Some(f), Some((t0, f0))) if f > f0 && f < 1.0 => {
                let left = now.duration_since(t0).as_secs_f64() * (1.0 - f) / (f - f0);
                format!(", {:.0} % done, about {left:.0} s left", 100.0 * f)
            }
            (Some(f), _) => format!(", {:.0} % done", 100.0 * f),
            (None, _) => ", before the peak (time left unknown)".to_owned(),
        });
        Some(line)
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        self.end();
        lock(&self.shared).stop = true;
        self.shared.wake.notify_all();
        if let Some(t) = self.ticker.take() {
            let _ = t.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn report(done: usize, fraction: Option<f64>) -> Report {
        Report {
            done,
            events: false,
            iterations: 0,
            load: 1.0,
            peak_load: 2.0,
            load_factor: 0.1,
            control: 0.1,
            dissipated: 0.5,
            fraction,
        }
    }

    #[test]
    fn lines_come_at_most_once_an_interval_with_an_estimate_once_known() {
        let mut rate = Rate::new();
        let t0 = rate.start;
        let s = Duration::from_secs(1);
        assert_eq!(rate.line("x", &report(1, None), t0, s), None, "quiet first");
        let a = rate.line("x", &report(2, None), t0 + s, s).unwrap();
        assert!(a.contains("2 steps") && a.contains("unknown"), "{a}");
        assert_eq!(
            rate.line("x", &report(3, Some(0.2)), t0 + 1500 * s / 1000, s),
            None
        );
        let b = rate
            .line("x", &report(4, Some(0.6)), t0 + 2500 * s / 1000, s)
            .unwrap();
        // 0.2 → 0.6 in one second: 0.4 left takes one more.
        assert!(
            b.contains("60 % done") && b.contains("about 1 s left"),
            "{b}"
        );
    }
}
