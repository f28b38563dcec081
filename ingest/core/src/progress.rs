//! Progress of long work: a message at a time, from whichever thread the work runs on.

/// Where long work (a bed's preparation, a DEM trial, a swim) says how far it has got. The
/// binary draws it under a progress bar; tests pass `&mut |_| {}`.
pub type Progress<'a> = dyn FnMut(&str) + Send + 'a;

/// Runs `run` on each item side by side (on the rayon pool's threads as they come free), their
/// progress through one lock; the results in the items' order.
pub fn par_each<T: Sync, R: Send, E: Send>(
    items: &[T],
    progress: &mut Progress,
    run: impl Fn(&T, &mut Progress) -> Result<R, E> + Sync,
) -> Result<Vec<R>, E> {
    use rayon::prelude::*;
    let shared = std::sync::Mutex::new(progress);
    items
        .par_iter()
        .map(|item| {
            let mut say = |m: &str| (shared.lock().unwrap_or_else(|e| e.into_inner()))(m);
            run(item, &mut say)
        })
        .collect()
}
