//! `simulate_many`: the runs on native threads with the GIL released, results in order, and a
//! progress line on a terminal.

use super::samples::Samples;
use super::spec::Spec;
use super::{execute_caught, outcome, Engine, Failure};
use pyo3::prelude::*;
use pyo3::types::PyTuple;
use std::io::{IsTerminal, Write};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// The runs on `threads` native threads (the GIL released), results in order. With `progress`
/// and stderr a terminal, a line counts the finished runs.
pub fn run_many<'py>(
    py: Python<'py>,
    specs: Vec<Spec>,
    threads: usize,
    progress: bool,
) -> PyResult<Vec<Bound<'py, PyTuple>>> {
    let n = specs.len();
    let threads = threads.clamp(1, n.max(1));
    let show = progress && n > 1 && std::io::stderr().is_terminal();
    let slots: Vec<Mutex<Option<Result<Samples, Failure>>>> = (0..n).map(|_| Mutex::new(None)).collect();
    let (next, done) = (AtomicUsize::new(0), AtomicUsize::new(0));
    py.detach(|| {
        std::thread::scope(|s| {
            for _ in 0..threads {
                s.spawn(|| loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    if i >= n {
                        break;
                    }
                    let r = execute_caught(&specs[i], Engine::Lean);
                    *slots[i].lock().unwrap_or_else(|e| e.into_inner()) = Some(r);
                    done.fetch_add(1, Ordering::Release);
                });
            }
            if show {
                let t0 = Instant::now();
                loop {
                    let k = done.load(Ordering::Acquire);
                    let mut err = std::io::stderr().lock();
                    let _ = write!(
                        err,
                        "\rc3p.simulate_many: {k}/{n} runs, {threads} threads, {:.1} s",
                        t0.elapsed().as_secs_f64()
                    );
                    if k == n {
                        let _ = writeln!(err);
                        break;
                    }
                    drop(err);
                    std::thread::sleep(Duration::from_millis(200));
                }
            }
        })
    });
    slots
        .into_iter()
        .map(|m| {
            let r = m.into_inner().unwrap_or_else(|e| e.into_inner()).expect("every run finished");
            outcome(py, r)
        })
        .collect()
}
