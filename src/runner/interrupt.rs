//! Ctrl-C during a sweep: the first SIGINT (or SIGTERM) asks the durable sweep to stop; its
//! part writer saves the trials completed so far, says how many and how to resume, and ends
//! the process with exit code 130. Trials still planning are lost (they rerun on resume). A
//! second signal ends the process at once (the default disposition is restored by the
//! first). Installed by the commands that sweep (`run`, `reproduce`); a library caller that
//! does not install it keeps the process's own handling.

use std::sync::atomic::{AtomicBool, Ordering};

static REQUESTED: AtomicBool = AtomicBool::new(false);

#[cfg(unix)]
extern "C" fn on_signal(sig: libc::c_int) {
    REQUESTED.store(true, Ordering::SeqCst);
    // SAFETY: signal() is async-signal-safe; the next signal gets the default action.
    unsafe {
        libc::signal(sig, libc::SIG_DFL);
    }
}

/// Installs the handler (SIGINT and SIGTERM; a no-op off Unix).
pub fn install() {
    #[cfg(unix)]
    // SAFETY: the handler only stores to an atomic and restores the default disposition.
    unsafe {
        libc::signal(libc::SIGINT, on_signal as *const () as libc::sighandler_t);
        libc::signal(libc::SIGTERM, on_signal as *const () as libc::sighandler_t);
    }
}

/// Whether a stop was asked for.
pub fn requested() -> bool {
    REQUESTED.load(Ordering::SeqCst)
}
