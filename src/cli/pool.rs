//! A pool of worker threads over a list of independent items (sweep jobs, benchmark runs).

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// The default number of workers: the machine's cores.
pub fn default_workers() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// Runs `work` on every item with `workers` threads, which take the items in list order;
/// returns the results in list order. Hand-written rather than a rayon pool: the items must be
/// taken strictly in list order (a sweep's runs bed by bed, so a bed's runs share it while it is
/// in memory and finished runs come in file order), which rayon's splitting does not promise.
pub fn run_pool<T: Sync, R: Send>(items: &[T], workers: usize, work: impl Fn(&T) -> R + Sync) -> Vec<R> {
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<R>>> = Mutex::new(items.iter().map(|_| None).collect());
    std::thread::scope(|s| {
        for _ in 0..workers.clamp(1, items.len().max(1)) {
            s.spawn(|| loop {
                let k = next.fetch_add(1, Ordering::Relaxed);
                let Some(item) = items.get(k) else { break };
                let result = work(item);
                results.lock().unwrap_or_else(|e| e.into_inner())[k] = Some(result);
            });
        }
    });
    results.into_inner().unwrap_or_else(|e| e.into_inner()).into_iter().map(|r| r.expect("every item was run")).collect()
}
