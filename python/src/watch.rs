//! A long call from Python: the work runs on a thread of its own with the GIL released, while
//! the calling thread wakes every few milliseconds to pass progress to the callback and to
//! check for Ctrl-C, which sets the library's stop flag (the run ends within its part) and is
//! raised as `KeyboardInterrupt`.

use amnav::Progress;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

/// How often the calling thread looks at the work.
const POLL: Duration = Duration::from_millis(20);

/// The thread pool a `threads` argument asks for: validated as `--threads` is, and built per
/// call so that every call may ask for its own; `None` is the global pool (every core).
pub fn pool(threads: Option<usize>) -> PyResult<rayon::ThreadPool> {
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        amnav::check_threads(n).map_err(crate::errors::to_py)?;
        builder = builder.num_threads(n);
    }
    builder
        .build()
        .map_err(|e| PyValueError::new_err(format!("threads=: cannot start the thread pool: {e}")))
}

/// Runs `work(progress, stop)` with the GIL released. `total` is what progress counts towards
/// (0: the work sets it); `callback(done, total)` is called as it advances and once at the end.
pub fn watched<T: Send>(
    py: Python<'_>,
    total: u64,
    callback: Option<Py<PyAny>>,
    work: impl FnOnce(Arc<Progress>, Arc<AtomicBool>) -> amnav::Result<T> + Send,
) -> PyResult<T> {
    let progress = Arc::new(Progress::silent());
    progress.set_total(total);
    let stop = Arc::new(AtomicBool::new(false));
    let (reporter, flag) = (progress.clone(), stop.clone());
    let mut raised: Option<PyErr> = None;
    let result = py.detach(|| {
        std::thread::scope(|scope| {
            let worker = scope.spawn(move || work(reporter, flag));
            let mut last = (u64::MAX, u64::MAX);
            // A short call (a world's file) ends within a millisecond or two: the naps grow
            // from 1 ms to POLL, so it is not kept waiting a whole POLL.
            let mut nap = Duration::from_millis(1);
            loop {
                let finished = worker.is_finished();
                if raised.is_none() {
                    Python::attach(|py| {
                        if let Err(e) = py.check_signals() {
                            stop.store(true, Ordering::SeqCst);
                            raised = Some(e);
                            return;
                        }
                        let now = (progress.done(), progress.total());
                        if let Some(cb) = &callback {
                            if now != last {
                                last = now;
                                if let Err(e) = cb.call1(py, now) {
                                    stop.store(true, Ordering::SeqCst);
                                    raised = Some(e);
                                }
                            }
                        }
                    });
                }
                if finished {
                    break;
                }
                std::thread::sleep(nap);
                nap = (nap * 2).min(POLL);
            }
            worker.join()
        })
    });
    if let Some(e) = raised {
        return Err(e);
    }
    match result {
        Ok(r) => r.map_err(crate::errors::to_py),
        Err(_) => Err(pyo3::exceptions::PyRuntimeError::new_err(
            "amnav: the run panicked; this is a bug, please report it",
        )),
    }
}
