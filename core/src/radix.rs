//! Stable LSD radix sort of integer keys: linear time for the voxel keys of a
//! scan, where a comparison sort was the dominant cost.

const DIGIT_BITS: u32 = 11;
const BUCKETS: usize = 1 << DIGIT_BITS;

/// Indices grouped by equal key, groups in increasing key order, indices in
/// increasing order inside a group (so the result is deterministic). Group `g`
/// is `order[starts[g]..starts[g + 1]]`.
pub fn group_by_key(keys: &[u64]) -> (Vec<u32>, Vec<usize>) {
    let key_bits = bits(keys.iter().copied().max().unwrap_or(0));
    let index_bits = bits(keys.len().saturating_sub(1) as u64);
    let (order, sorted_keys): (Vec<u32>, Vec<u64>) = if key_bits + index_bits <= 64 {
        // One word per key with its index in the low bits: half the memory
        // traffic of (key, index) pairs, and only the key's digits are sorted.
        let mut words: Vec<u64> = keys.iter().enumerate().map(|(i, &k)| (k << index_bits) | i as u64).collect();
        radix_sort(&mut words, |w| w, index_bits, index_bits + key_bits);
        let mask = (1u64 << index_bits) - 1;
        words.into_iter().map(|w| ((w & mask) as u32, w >> index_bits)).unzip()
    } else {
        let mut pairs: Vec<(u64, u32)> = keys.iter().enumerate().map(|(i, &k)| (k, i as u32)).collect();
        radix_sort(&mut pairs, |p| p.0, 0, key_bits);
        pairs.into_iter().map(|p| (p.1, p.0)).unzip()
    };
    let mut starts: Vec<usize> =
        (0..sorted_keys.len()).filter(|&i| i == 0 || sorted_keys[i] != sorted_keys[i - 1]).collect();
    starts.push(order.len());
    (order, starts)
}

fn bits(v: u64) -> u32 {
    64 - v.leading_zeros()
}

/// Sorts `items` stably by bits `[from, to)` of `key(item)`.
fn radix_sort<T: Copy + Default>(items: &mut Vec<T>, key: impl Fn(T) -> u64, from: u32, to: u32) {
    let mut scratch = vec![T::default(); items.len()];
    let mut shift = from;
    while shift < to {
        let digit = |t: T| ((key(t) >> shift) as usize) & (BUCKETS - 1);
        let mut counts = [0usize; BUCKETS];
        for &t in items.iter() {
            counts[digit(t)] += 1;
        }
        let mut start = 0;
        for c in counts.iter_mut() {
            let n = *c;
            *c = start;
            start += n;
        }
        for &t in items.iter() {
            let b = digit(t);
            scratch[counts[b]] = t;
            counts[b] += 1;
        }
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
