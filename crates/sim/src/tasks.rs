//! The tasks of a pass over the body primitives: consecutive ranges cut so that each holds
//! about the same work, run in parallel by splitting in halves (`rayon::join`, no allocation).
//!
//! A pass over a subset (the seeds reached by changed bulges, the primitives left with contact
//! pieces) finds its primitives bunched: the rain's pile is the primitives spawned first, so
//! ranges of equal length gave one thread every correction pass of a landing step while the
//! other waited (session 21: 0 against 843 microseconds of work in a pass). Each primitive
//! writes only its own seeds and output, so where the cuts fall changes no bit.

/// Cuts `0..len` into at most `tasks` consecutive ranges of about equal total `weight`
/// (ranges holding no weight are merged into their neighbours): `bounds` gets the ranges'
/// starts and, last, `len`. With one task, or no weight at all, it holds `[0, len]` (one task
/// weighs nothing).
pub(crate) fn cut(bounds: &mut Vec<usize>, len: usize, tasks: usize, weight: impl Fn(usize) -> u64) {
    bounds.clear();
    bounds.push(0);
    if tasks <= 1 {
        bounds.push(len);
        return;
    }
    let total: u64 = (0..len).map(&weight).sum();
    let tasks = (tasks as u64).clamp(1, total.max(1));
    let (mut acc, mut next) = (0u64, 1u64);
    for i in 0..len {
        acc += weight(i);
        // cut after `i` once the weight so far reaches the next task's share
        if next < tasks && acc * tasks >= next * total && i + 1 < len {
            bounds.push(i + 1);
            while next < tasks && acc * tasks >= next * total {
                next += 1;
            }
        }
    }
    bounds.push(len);
}

/// Runs `job(first, items, outs, scratch)` for each range of `bounds` (from `cut`), with the
/// range's `per` items a primitive of `items` (its seeds), its entries of `outs` and one
/// scratch of `scratch` (at least as many as ranges), in parallel on the current rayon pool.
pub(crate) fn run<T: Send, O: Send, S: Send>(bounds: &[usize], per: usize, items: &mut [T], outs: &mut [O], scratch: &mut [S], job: &(impl Fn(usize, &mut [T], &mut [O], &mut S) + Sync)) {
    let tasks = bounds.len() - 1;
    if tasks == 1 {
        job(bounds[0], items, outs, &mut scratch[0]);
        return;
    }
    let half = tasks / 2;
    let mid = bounds[half] - bounds[0];
    let (items_a, items_b) = items.split_at_mut(mid * per);
    let (outs_a, outs_b) = outs.split_at_mut(mid);
    let (scratch_a, scratch_b) = scratch.split_at_mut(half);
    rayon::join(|| run(&bounds[..=half], per, items_a, outs_a, scratch_a, job), || run(&bounds[half..], per, items_b, outs_b, scratch_b, job));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cuts_balance_the_weight() {
        let mut b = Vec::new();
        // weight bunched at the start, as a landing pile's
        cut(&mut b, 1000, 4, |i| (i < 100) as u64);
        assert_eq!(b, vec![0, 25, 50, 75, 1000]);
        cut(&mut b, 10, 4, |_| 1);
        assert_eq!(b.len(), 5);
        assert_eq!((b[0], b[4]), (0, 10));
        assert!(b.windows(2).all(|w| w[1] > w[0] && w[1] - w[0] <= 3), "{b:?}");
        // fewer weighted items than tasks: one range each
        cut(&mut b, 10, 8, |i| (i == 3 || i == 7) as u64);
        assert_eq!(b, vec![0, 4, 10]);
        cut(&mut b, 10, 8, |_| 0);
        assert_eq!(b, vec![0, 10]);
        cut(&mut b, 10, 1, |_| panic!("one task weighs nothing"));
        assert_eq!(b, vec![0, 10]);
        cut(&mut b, 0, 8, |_| 1);
        assert_eq!(b, vec![0, 0]);
    }

    #[test]
    fn run_visits_every_item_once_in_its_range() {
        let mut b = Vec::new();
        cut(&mut b, 37, 6, |i| i as u64 % 5);
        let mut items = vec![0u32; 37 * 3];
        let mut outs = vec![0usize; 37];
        let mut scratch = vec![0u8; b.len() - 1];
        let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
        pool.install(|| {
            run(&b, 3, &mut items, &mut outs, &mut scratch, &|first, it: &mut [u32], o: &mut [usize], s: &mut u8| {
                *s += 1;
                for (k, o) in o.iter_mut().enumerate() {
                    *o = first + k;
                    it[3 * k..3 * k + 3].iter_mut().for_each(|x| *x += 1);
                }
            })
        });
        assert_eq!(outs, (0..37).collect::<Vec<_>>());
        assert!(items.iter().all(|&x| x == 1));
        assert!(scratch.iter().all(|&s| s == 1));
    }
}
