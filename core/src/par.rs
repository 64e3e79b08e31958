//! Order-keeping parallel helpers for the per-scan passes.
//!
//! rayon's `filter`/`flat_map` followed by `collect` gathers through a linked
//! list of pieces; on a scan's 10⁵ returns each such pass cost about a
//! millisecond at 2 threads (criterion's prepare bench), one vector per chunk
//! joined in order a fraction of that.

use std::ops::Range;

use rayon::prelude::*;

/// Indices per task of [`indices_where`].
const CHUNK: usize = 8192;

/// `fill(range, out)` over consecutive ranges of `chunk` indices of `0..n`, in
/// parallel; the outputs joined in range order.
pub fn flat_map_ranges<T: Send>(n: usize, chunk: usize, fill: impl Fn(Range<usize>, &mut Vec<T>) + Sync) -> Vec<T> {
    let chunk = chunk.max(1);
    let parts: Vec<Vec<T>> = (0..n.div_ceil(chunk))
        .into_par_iter()
        .map(|c| {
            let mut out = Vec::new();
            fill(c * chunk..((c + 1) * chunk).min(n), &mut out);
            out
        })
        .collect();
    let mut all = Vec::with_capacity(parts.iter().map(Vec::len).sum());
    for part in parts {
        all.extend(part);
    }
    all
}

/// The indices `i < n` where `keep(i)`, ascending.
pub fn indices_where(n: usize, keep: impl Fn(usize) -> bool + Sync) -> Vec<usize> {
    flat_map_ranges(n, CHUNK, |range, out| out.extend(range.filter(|&i| keep(i))))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn indices_are_those_a_serial_filter_keeps() {
        for n in [0, 1, CHUNK - 1, CHUNK, 3 * CHUNK + 17] {
            let keep = |i: usize| (i * 7919) % 5 < 2;
            let want: Vec<usize> = (0..n).filter(|&i| keep(i)).collect();
            assert_eq!(indices_where(n, keep), want, "n = {n}");
        }
    }

    #[test]
    fn ranges_are_joined_in_order() {
        let repeat =
            |range: Range<usize>, out: &mut Vec<usize>| range.for_each(|i| out.extend(std::iter::repeat_n(i, i % 3)));
        let want: Vec<usize> = (0..1000).flat_map(|i| std::iter::repeat_n(i, i % 3)).collect();
        assert_eq!(flat_map_ranges(1000, 7, repeat), want);
        assert!(flat_map_ranges(0, 7, repeat).is_empty());
    }
}
