//! Progress on stderr for runs that take more than a second: a run that finishes quickly prints
//! nothing; in a longer one, every phase still running a quarter of a second after it started
//! (and once the run is a second old) is named, with its duration when it ends. Short phases stay
//! silent, so the lines name where the time goes.
//!
//! [`Progress::with_sink`] hands every line to a function instead, at once and without the
//! quiet periods (the Python module's progress callback).

use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How long a run stays quiet.
const QUIET: Duration = Duration::from_secs(1);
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

    /// Seconds since the reporter was made.
    pub fn elapsed(&self) -> f64 {
        lock(&self.shared).start.elapsed().as_secs_f64()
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
