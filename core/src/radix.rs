//! Stable LSD radix sort of integer keys: linear time for the voxel keys of a
//! scan, where a comparison sort was the dominant cost; and the stable,
//! parallel counting sort it is made of.

use rayon::prelude::*;

use crate::par::indices_where;

/// 8-bit digits: four passes over a scan's ~29-bit voxel keys beat three
/// 11-bit ones, whose 2048 scattered write streams miss the caches.
const DIGIT_BITS: u32 = 8;
const BUCKETS: usize = 1 << DIGIT_BITS;

/// Indices grouped by equal key, groups in increasing key order, indices in
/// increasing order inside a group (so the result is deterministic). Group `g`
/// is `order[starts[g]..starts[g + 1]]`.
pub fn group_by_key(keys: &[u64]) -> (Vec<u32>, Vec<usize>) {
    let key_bits = bits(keys.par_iter().copied().max().unwrap_or(0));
    let index_bits = bits(keys.len().saturating_sub(1) as u64);
    let (order, starts): (Vec<u32>, Vec<usize>) = if key_bits + index_bits <= 64 {
        // One word per key with its index in the low bits: half the memory
        // traffic of (key, index) pairs, and only the key's digits are sorted.
        let mut words: Vec<u64> = keys.par_iter().enumerate().map(|(i, &k)| (k << index_bits) | i as u64).collect();
        radix_sort(&mut words, |w| w, index_bits, index_bits + key_bits);
        let mask = (1u64 << index_bits) - 1;
        let order = words.par_iter().map(|w| (w & mask) as u32).collect();
        (order, run_starts(words.len(), |i| words[i] >> index_bits))
    } else {
        let mut pairs: Vec<(u64, u32)> = keys.iter().enumerate().map(|(i, &k)| (k, i as u32)).collect();
        radix_sort(&mut pairs, |p| p.0, 0, key_bits);
        (pairs.par_iter().map(|p| p.1).collect(), run_starts(pairs.len(), |i| pairs[i].0))
    };
    (order, starts)
}

/// Where each run of equal sorted keys starts, and the end.
pub fn run_starts<K: PartialEq>(n: usize, key: impl Fn(usize) -> K + Sync) -> Vec<usize> {
    let mut starts = indices_where(n, |i| i == 0 || key(i) != key(i - 1));
    starts.push(n);
    starts
}

/// Bits needed to write `v`.
pub fn bits(v: u64) -> u32 {
    64 - v.leading_zeros()
}

/// Below this many items a sort pass runs on one thread.
const PARALLEL_MIN: usize = 1 << 14;

/// A stable counting sort into `out`: each of `parts`, in order, yields its
/// `(bucket, item)`s. Parts count their buckets (in parallel), then each writes
/// its items into its own runs of `out` (bucket by bucket, parts in order
/// inside a bucket), so the result is that of one serial pass whatever the
/// number of parts. Returns where each bucket starts in `out`, and the end.
///
/// # Panics
/// If the parts do not yield exactly `out.len()` items, or a bucket ≥ `buckets`.
pub fn scatter_by_bucket<P, T, I>(
    parts: &[P],
    buckets: usize,
    items: impl Fn(&P) -> I + Sync,
    out: &mut [T],
) -> Vec<usize>
where
    P: Sync,
    T: Send,
    I: Iterator<Item = (usize, T)>,
{
    let counts: Vec<Vec<usize>> = parts
        .par_iter()
        .map(|part| {
            let mut c = vec![0usize; buckets];
            for (b, _) in items(part) {
                c[b] += 1;
            }
            c
        })
        .collect();
    let mut starts = Vec::with_capacity(buckets + 1);
    starts.push(0);
    for b in 0..buckets {
        starts.push(starts[b] + counts.iter().map(|c| c[b]).sum::<usize>());
    }
    assert_eq!(starts[buckets], out.len(), "the parts yield one item per output slot");
    // Cut the output into the (bucket, part) runs, in that order.
    let mut runs: Vec<Vec<&mut [T]>> = counts.iter().map(|_| Vec::with_capacity(buckets)).collect();
    let mut rest: &mut [T] = out;
    for b in 0..buckets {
        for (p, c) in counts.iter().enumerate() {
            let (run, tail) = std::mem::take(&mut rest).split_at_mut(c[b]);
            runs[p].push(run);
            rest = tail;
        }
    }
    parts.par_iter().zip(runs.par_iter_mut()).for_each(|(part, runs)| {
        let mut fill = vec![0usize; buckets];
        for (b, t) in items(part) {
            runs[b][fill[b]] = t;
            fill[b] += 1;
        }
    });
    starts
}

/// The `n` words that `parts` yield, in order, sorted stably by their bits
/// `[from, to)` (at least one pass); the first pass reads them from the parts.
pub fn sort_words<P, I>(parts: &[P], words: impl Fn(&P) -> I + Sync, n: usize, from: u32, to: u32) -> Vec<u64>
where
    P: Sync,
    I: Iterator<Item = u64>,
{
    let mut out = vec![0u64; n];
    let digit = move |w: u64| ((w >> from) as usize) & (BUCKETS - 1);
    scatter_by_bucket(parts, BUCKETS, |p| words(p).map(move |w| (digit(w), w)), &mut out);
    if from + DIGIT_BITS < to {
        radix_sort(&mut out, |w| w, from + DIGIT_BITS, to);
    }
    out
}

/// Sorts `items` stably by bits `[from, to)` of `key(item)`, one digit per
/// [`scatter_by_bucket`] pass with one part per thread.
fn radix_sort<T: Copy + Default + Send + Sync>(items: &mut Vec<T>, key: impl Fn(T) -> u64 + Sync, from: u32, to: u32) {
    let n = items.len();
    let parts = if n < PARALLEL_MIN { 1 } else { rayon::current_num_threads().clamp(1, 8) };
    let part_len = n.div_ceil(parts).max(1);
    let mut scratch = vec![T::default(); n];
    let mut shift = from;
    while shift < to {
        let digit = |t: T| ((key(t) >> shift) as usize) & (BUCKETS - 1);
        let chunks: Vec<&[T]> = items.chunks(part_len).collect();
        scatter_by_bucket(&chunks, BUCKETS, |part| part.iter().map(|&t| (digit(t), t)), &mut scratch);
        std::mem::swap(items, &mut scratch);
        shift += DIGIT_BITS;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Groups by a stable comparison sort.
    fn reference(keys: &[u64]) -> (Vec<u32>, Vec<usize>) {
        let mut order: Vec<u32> = (0..keys.len() as u32).collect();
        order.sort_by_key(|&i| keys[i as usize]);
        let mut starts: Vec<usize> =
            (0..order.len()).filter(|&i| i == 0 || keys[order[i] as usize] != keys[order[i - 1] as usize]).collect();
        starts.push(order.len());
        (order, starts)
    }

    #[test]
    fn parallel_passes_group_like_a_stable_comparison_sort() {
        let keys: Vec<u64> = (0..100_000u64).map(|i| i.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 44).collect();
        for threads in [1, 2, 3] {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            assert_eq!(pool.install(|| group_by_key(&keys)), reference(&keys), "{threads} threads");
        }
    }

    #[test]
    fn groups_like_a_stable_comparison_sort() {
        let keys: Vec<u64> = (0..10_000u64).map(|i| i.wrapping_mul(2_654_435_761) % 5_000_000_007 % 3000).collect();
        assert_eq!(group_by_key(&keys), reference(&keys));
        assert_eq!(group_by_key(&[]), (vec![], vec![0]));
        assert_eq!(group_by_key(&[5]), (vec![0], vec![0, 1]));
        // Keys too wide to share a word with their index take the pair path.
        let wide = [u64::MAX, 0, u64::MAX, 1 << 40];
        assert_eq!(group_by_key(&wide), (vec![1, 3, 0, 2], vec![0, 1, 2, 4]));
    }
}
