//! SIGINT (Ctrl-C) and SIGTERM during a command: the run's temporary output folder is removed,
//! a line on stderr says so, and the process exits with $128 + n$ (130 for SIGINT, 143 for
//! SIGTERM), as shells report a process ended by that signal.
//!
//! The signals are received by `signal-hook`'s iterator on a thread of its own (no code runs
//! inside the signal handler but the crate's, and `unsafe` stays forbidden here). That thread
//! takes the lock of the list of live temporary folders ([`crate::output::remove_live_folders`])
//! and never gives it back: a folder is either committed before (and is then the complete
//! output) or removed, never half-renamed. A `kill -9` cannot be caught; its temporary folder is
//! removed by the next run into the same folder.

/// Starts the thread that handles SIGINT and SIGTERM (a no-op where there are no Unix
/// signals).
///
/// # Errors
/// The operating system refused to register the handler.
#[cfg(unix)]
pub fn install() -> std::io::Result<()> {
    use signal_hook::consts::{SIGINT, SIGTERM};
    use signal_hook::iterator::Signals;

    let mut signals = Signals::new([SIGINT, SIGTERM])?;
    std::thread::Builder::new()
        .name("rbsm-signals".into())
        .spawn(move || {
            if let Some(signal) = signals.forever().next() {
                let name = if signal == SIGINT {
                    "SIGINT"
                } else {
                    "SIGTERM"
                };
                let removed = crate::output::remove_live_folders();
                let what = if removed.is_empty() {
                    "no output was written".to_owned()
                } else {
                    removed
                        .iter()
                        .map(|p| format!("removed `{}`", p.display()))
                        .collect::<Vec<_>>()
                        .join(", ")
                };
                // Only a folder set aside by a commit (`.old`) means the new output is in place.
                let replaced = removed
                    .iter()
                    .any(|p| p.extension().is_some_and(|e| e == "old"));
                let outcome = if replaced {
                    "the new output is complete"
                } else {
                    "the output folder was not replaced"
                };
                eprintln!("rbsm: interrupted by {name}; {what}; {outcome}");
                std::process::exit(128 + signal);
            }
        })?;
    Ok(())
}

/// Starts the thread that handles SIGINT and SIGTERM (a no-op where there are no Unix
/// signals).
///
/// # Errors
/// Never here.
#[cfg(not(unix))]
pub fn install() -> std::io::Result<()> {
    Ok(())
}
