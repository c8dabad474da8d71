//! Ctrl-C: one cancellation token for the whole process, set by the handler and passed to
//! every run (the library polls it at every step).

use rod_core::run::CancelToken;
use std::sync::OnceLock;

/// The process's cancellation token.
pub fn token() -> &'static CancelToken {
    static TOKEN: OnceLock<CancelToken> = OnceLock::new();
    TOKEN.get_or_init(CancelToken::new)
}

/// Installs the Ctrl-C handler once (later calls are no-ops).
pub fn install() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let t = token().clone();
        let _ = ctrlc::set_handler(move || t.cancel());
    });
}
