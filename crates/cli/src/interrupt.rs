//! SIGINT and SIGTERM end a run at its current step instead of killing the process: the run
//! asks [`Interrupt::raised`] before every step, stops there, completes the files it has, and
//! the command exits with code 130.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// Raised by SIGINT or SIGTERM once [`Interrupt::install`] has run.
#[derive(Clone)]
pub struct Interrupt(Arc<AtomicBool>);

impl Interrupt {
    /// Catches SIGINT and SIGTERM from now on. A second signal while the first is handled still
    /// only raises the flag: the run is already stopping at its next step.
    pub fn install() -> Result<Interrupt, String> {
        let flag = Arc::new(AtomicBool::new(false));
        for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
            signal_hook::flag::register(signal, Arc::clone(&flag))
                .map_err(|e| format!("cannot catch signal {signal}: {e}"))?;
        }
        Ok(Interrupt(flag))
    }

    /// Whether a signal arrived.
    pub fn raised(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}
