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

#[cfg(test)]
mod tests {
    use super::*;

    /// Side by side, the results still come in the items' order, every message reaches the one
    /// progress, and a failing item fails the whole with its own error.
    #[test]
    fn trials_side_by_side_keep_their_order() {
        let items: Vec<u64> = (0..16).collect();
        let mut said = Vec::new();
        let out = par_each(&items, &mut |m: &str| said.push(m.to_string()), |&i, progress| {
            progress(&format!("item {i}"));
            // Unequal work, so items finish out of order.
            let spin = (0..(16 - i) * 20_000).fold(i, |a, k| a.wrapping_mul(31).wrapping_add(k));
            Ok::<_, String>((i, spin))
        })
        .unwrap();
        assert_eq!(out.iter().map(|o| o.0).collect::<Vec<_>>(), items);
        assert_eq!(said.len(), 16);
        let failed = par_each(&items, &mut |_: &str| {}, |&i, _| if i == 11 { Err("item 11 failed".to_string()) } else { Ok(i) });
        assert_eq!(failed.unwrap_err(), "item 11 failed");
    }
}
