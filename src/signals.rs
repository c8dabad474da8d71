//! Ctrl-C (SIGINT) and SIGTERM: one cancellation token for the whole process, set by either
//! signal and passed to every run (the library polls it at every step). The exit code tells
//! which arrived: 130 for SIGINT, 143 for SIGTERM (interface.md).

use rod_core::run::CancelToken;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};

struct Signals {
    token: CancelToken,
    term: Arc<AtomicBool>,
}

fn signals() -> &'static Signals {
    static S: OnceLock<Signals> = OnceLock::new();
    S.get_or_init(|| Signals {
        token: CancelToken::new(),
        term: Arc::new(AtomicBool::new(false)),
    })
}

/// The process's cancellation token.
pub fn token() -> &'static CancelToken {
    &signals().token
}

/// Installs the SIGINT and SIGTERM handlers once (later calls are no-ops). Each handler is one
/// atomic store (async-signal-safe), done by signal-hook.
pub fn install() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let s = signals();
        let flag = s.token.shared_flag();
        let _ = signal_hook::flag::register(signal_hook::consts::SIGINT, Arc::clone(&flag));
        let _ = signal_hook::flag::register(signal_hook::consts::SIGTERM, flag);
        let _ = signal_hook::flag::register(signal_hook::consts::SIGTERM, Arc::clone(&s.term));
    });
}

/// The exit code of an interrupted command: 143 after SIGTERM, 130 after SIGINT.
pub fn interrupt_exit_code() -> i32 {
    if signals().term.load(Ordering::SeqCst) {
        crate::error::EXIT_TERMINATED
    } else {
        crate::error::EXIT_INTERRUPTED
    }
}
