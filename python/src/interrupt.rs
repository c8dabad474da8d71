//! Running Rust computations without the GIL and with Ctrl-C.
//!
//! [`run_interruptible`] runs the computation on a worker thread with the GIL released; the
//! calling thread wakes every [`POLL`] to run Python's signal handlers
//! (`PyErr_CheckSignals`). When a handler raises (Ctrl-C: `KeyboardInterrupt`), the run's
//! [`CancelToken`] is set, the computation stops at its next step (the models read the token
//! at every step), and the exception is returned once the worker has finished, so nothing is
//! left running or half-written.

use bendprop::rod_core::run::CancelToken;
use pyo3::prelude::*;
use std::sync::mpsc::{channel, RecvTimeoutError};
use std::time::Duration;

/// How often the signal handlers run during a computation.
pub const POLL: Duration = Duration::from_millis(20);

/// Runs `f` with the GIL released, polling Python's signal handlers; a handler's exception
/// (e.g. `KeyboardInterrupt`) cancels `cancel` and is returned after `f` has returned.
pub fn run_interruptible<T, F>(py: Python<'_>, cancel: &CancelToken, f: F) -> PyResult<T>
where
    F: FnOnce() -> T + Send,
    T: Send,
{
    let mut pending: Option<PyErr> = None;
    let joined = py.detach(|| {
        std::thread::scope(|scope| {
            let (tx, rx) = channel::<()>();
            let worker = scope.spawn(move || {
                let out = f();
                let _ = tx.send(());
                out
            });
            loop {
                match rx.recv_timeout(POLL) {
                    Ok(()) | Err(RecvTimeoutError::Disconnected) => break,
                    Err(RecvTimeoutError::Timeout) => {
                        if pending.is_none() {
                            if let Err(e) = Python::attach(|py| py.check_signals()) {
                                cancel.cancel();
                                pending = Some(e);
                            }
                        }
                    }
                }
            }
            worker.join()
        })
    });
    let out = joined.map_err(crate::errors::panic_error)?;
    match pending {
        Some(e) => Err(e),
        None => Ok(out),
    }
}
