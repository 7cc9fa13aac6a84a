//! Ctrl-C (SIGINT) and SIGTERM, handled alike.
//!
//! A command that can stop cleanly part-way (`teleop qc`, `teleop experiment`) holds a
//! [`Stoppable`] while it runs: the first signal then asks it to stop (it finishes the running
//! cells or runs, writes what it has and reports itself interrupted, exit 0), a second one ends
//! the process at once. Any other command is ended at once by the first signal, with a one-line
//! message and exit 1 (the computation did not complete). Files are written atomically
//! ([`crate::outdir`]), so no signal leaves a half-written output.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

/// The stop flags of the running [`Stoppable`]s, by id.
static FLAGS: Mutex<Vec<(u64, Arc<AtomicBool>)>> = Mutex::new(Vec::new());
/// Set by the first signal that found a [`Stoppable`].
static REQUESTED: AtomicBool = AtomicBool::new(false);

/// Install the handler (once, from `main`). A failure to install leaves the default behaviour
/// (the signal ends the process): nothing depends on it but the grace of a stop.
pub fn install() {
    let _ = ctrlc::set_handler(|| {
        if !REQUESTED.load(Ordering::SeqCst) {
            let flags = FLAGS.lock().unwrap_or_else(|p| p.into_inner());
            if !flags.is_empty() {
                for (_, f) in flags.iter() {
                    f.store(true, Ordering::SeqCst);
                }
                REQUESTED.store(true, Ordering::SeqCst);
                eprintln!(
                    "teleop: stopping after the running steps (the results so far are kept); \
                     signal again to end at once"
                );
                return;
            }
        }
        eprintln!("error: interrupted (Ctrl-C or SIGTERM) before the computation completed");
        std::process::exit(1);
    });
}

/// While alive, a SIGINT or SIGTERM sets `flag` (the command's stop flag) instead of ending
/// the process; a second signal still ends it.
#[derive(Debug)]
pub struct Stoppable(u64);

impl Stoppable {
    /// Let a signal stop the running command through `flag`.
    pub fn new(flag: Arc<AtomicBool>) -> Self {
        static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
        let id = NEXT.fetch_add(1, Ordering::SeqCst);
        FLAGS
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .push((id, flag));
        Stoppable(id)
    }
}

impl Drop for Stoppable {
    fn drop(&mut self) {
        FLAGS
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .retain(|(id, _)| *id != self.0);
    }
}
