//! Stable LSD radix sort of `(key, payload)` pairs: linear time for the
//! voxel keys of a scan, where a comparison sort was the dominant cost.

const DIGIT_BITS: u32 = 11;
const BUCKETS: usize = 1 << DIGIT_BITS;

/// Sorts by key; equal keys keep their order (so the result is deterministic).
pub fn sort_pairs(pairs: &mut Vec<(u64, u32)>) {
    let max = pairs.iter().map(|p| p.0).max().unwrap_or(0);
    let bits = 64 - max.leading_zeros();
    let mut scratch = vec![(0u64, 0u32); pairs.len()];
    let mut shift = 0;
    while shift < bits {
        let mut counts = [0usize; BUCKETS];
        for p in pairs.iter() {
            counts[((p.0 >> shift) as usize) & (BUCKETS - 1)] += 1;
        }
        let mut start = 0;
        for c in counts.iter_mut() {
            let n = *c;
            *c = start;
            start += n;
        }
        for &p in pairs.iter() {
            let b = ((p.0 >> shift) as usize) & (BUCKETS - 1);
            scratch[counts[b]] = p;
            counts[b] += 1;
        }
        std::mem::swap(pairs, &mut scratch);
        shift += DIGIT_BITS;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sorts_like_a_stable_comparison_sort() {
        let mut v: Vec<(u64, u32)> =
            (0..10_000u32).map(|i| ((i as u64).wrapping_mul(2_654_435_761) % 5_000_000_007 % 3000, i)).collect();
        let mut want = v.clone();
        want.sort_by_key(|p| p.0);
        sort_pairs(&mut v);
        assert_eq!(v, want);
        let mut empty: Vec<(u64, u32)> = Vec::new();
        sort_pairs(&mut empty);
        let mut big = vec![(u64::MAX, 1), (0, 2), (u64::MAX, 0)];
        sort_pairs(&mut big);
        assert_eq!(big, vec![(0, 2), (u64::MAX, 1), (u64::MAX, 0)]);
    }
}
