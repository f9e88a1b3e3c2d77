//! Ctrl-C (SIGINT) and SIGTERM during a run: the first asks the run to stop at the end of the
//! step it is in, with every output of that step written and a checkpoint to resume from; a
//! second one ends the program at once, for a run whose writing hangs. Either way the exit
//! status is 130.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// Exit status of an interrupted run (128 + SIGINT, the shells' convention for Ctrl-C; used
/// for SIGTERM too, so that a script sees one status for "interrupted").
pub const EXIT_STATUS: u8 = 130;

/// Which termination signal has arrived, if any.
pub struct Interrupt {
    signal: Arc<AtomicUsize>,
}

impl Interrupt {
    /// Installs the handlers of SIGINT and SIGTERM (on other platforms than Unix: none, the
    /// default behaviour stays).
    pub fn install() -> Result<Self, String> {
        let signal = Arc::new(AtomicUsize::new(0));
        #[cfg(unix)]
        {
            use signal_hook::consts::{SIGINT, SIGTERM};
            use signal_hook::flag;
            let fail = |e: std::io::Error| format!("cannot install the signal handlers: {e}");
            // Set by the first signal; the exit action, registered before it, then fires on
            // the second.
            let armed = Arc::new(AtomicBool::new(false));
            for sig in [SIGINT, SIGTERM] {
                flag::register_conditional_shutdown(sig, i32::from(EXIT_STATUS), Arc::clone(&armed)).map_err(fail)?;
                flag::register(sig, Arc::clone(&armed)).map_err(fail)?;
                flag::register_usize(sig, Arc::clone(&signal), sig as usize).map_err(fail)?;
            }
        }
        Ok(Self { signal })
    }

    /// The name of the signal received, if one was.
    pub fn received(&self) -> Option<&'static str> {
        match self.signal.load(Ordering::Relaxed) {
            0 => None,
            2 => Some("SIGINT"),
            15 => Some("SIGTERM"),
            _ => Some("a termination signal"),
        }
    }
}
