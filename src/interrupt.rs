//! SIGINT, SIGTERM and SIGHUP: remove the temporary files being written (see
//! `platoon_sim::export::track_temp`), then exit with 128 + the signal's
//! number (130 for SIGINT, 143 for SIGTERM), as a shell reports it.

use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
use signal_hook::iterator::Signals;

/// Starts the thread that waits for the signals. Without it (the handlers
/// cannot be installed) the signals keep their default action.
pub fn install() {
    let Ok(mut signals) = Signals::new([SIGINT, SIGTERM, SIGHUP]) else {
        return;
    };
    std::thread::spawn(move || {
        if let Some(sig) = signals.forever().next() {
            platoon_sim::export::remove_temporaries_and_exit(128 + sig);
        }
    });
}
