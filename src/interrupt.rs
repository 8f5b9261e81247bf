//! Ctrl-C stops a command within its current part (a batch's instance, a dispatch on the GPU)
//! instead of killing it: the command drops the unfinished part, keeps what is on disk, and
//! exits 130. A second Ctrl-C exits at once.

use amnav_engine::stdout::noteln;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};

/// Set by Ctrl-C, once [`stop_on_ctrl_c`] is called.
static STOP: OnceLock<Arc<AtomicBool>> = OnceLock::new();

/// The flag Ctrl-C sets: what a command's engine watches.
pub fn stop_flag() -> Arc<AtomicBool> {
    STOP.get_or_init(|| Arc::new(AtomicBool::new(false)))
        .clone()
}

/// Makes Ctrl-C set [`stop_flag`], saying `stopping` on stderr (what is kept); returns the flag.
pub fn stop_on_ctrl_c(stopping: &'static str) -> Arc<AtomicBool> {
    let stop = stop_flag();
    let flag = stop.clone();
    // A second handler cannot be set; the first one does the same.
    let _ = ctrlc::set_handler(move || {
        if flag.swap(true, Ordering::SeqCst) {
            // A second Ctrl-C stops at once; nothing half-written looks complete.
            std::process::exit(130);
        }
        noteln!("{stopping} (Ctrl-C again to stop now)");
    });
    stop
}
