//! The mutants of [`Target`](super::Target): a deterministic random number
//! generator and the byte (and, for text, number-token) mutations drawn from it.

/// At most this many mutations are stacked in one mutant.
const MAX_STACK: usize = 4;

/// splitmix64: tiny, fast and fully determined by its seed.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in `0..n`; `n` must be positive.
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
}

/// Values that sit on the edges of integer types, written little endian in 1, 2, 4 or 8 bytes.
const INTERESTING: [u64; 15] = [
    0,
    1,
    0x7f,
    0x80,
    0xff,
    0x7fff,
    0x8000,
    0xffff,
    0x7fff_ffff,
    0x8000_0000,
    0xffff_ffff,
    1 << 40,
    i64::MAX as u64,
    i64::MIN as u64,
    u64::MAX,
];

/// Numbers a text format should refuse or survive.
const EXTREME_NUMBERS: [&str; 11] =
    ["-1", "0", "1", "1e30", "-1e30", "nan", "inf", "99999999999", "-99999999999", "4294967296", "1e-30"];

/// Makes mutants of a set of seeds.
#[derive(Clone, Debug)]
pub struct Mutator {
    seeds: Vec<Vec<u8>>,
    text: bool,
    max_len: usize,
}

impl Mutator {
    /// `text`: the seeds are text, so number tokens are also replaced by extreme ones.
    pub fn new(seeds: Vec<Vec<u8>>, text: bool) -> Self {
        assert!(!seeds.is_empty(), "a mutator needs at least one seed");
        // Growth is bounded so that a case costs about what a seed does.
        let max_len = 2 * seeds.iter().map(Vec::len).max().unwrap_or(0) + 64;
        Mutator { seeds, text, max_len }
    }

    /// One mutant: a seed with one to four mutations, equal to none of the
    /// seeds (they are run as they are anyway).
    pub fn mutant(&self, rng: &mut Rng) -> Vec<u8> {
        let seed = &self.seeds[rng.below(self.seeds.len())];
        let mut data = seed.clone();
        for _ in 0..1 + rng.below(MAX_STACK) {
            self.mutate(&mut data, rng);
        }
        data.truncate(self.max_len);
        // Each pass changes the data; a handful of seeds cannot catch it for long.
        while self.seeds.contains(&data) {
            match data.len() {
                0 => data.push(rng.next_u64() as u8),
                n => data[rng.below(n)] ^= 1 << rng.below(8),
            }
        }
        data
    }

    fn mutate(&self, data: &mut Vec<u8>, rng: &mut Rng) {
        if data.is_empty() {
            return insert_random(data, rng);
        }
        if self.text && rng.below(5) < 2 && replace_number(data, rng) {
            return;
        }
        let len = data.len();
        match rng.below(9) {
            0 => data[rng.below(len)] ^= 1 << rng.below(8),
            1 => data[rng.below(len)] = rng.next_u64() as u8,
            2 => {
                let width = [1, 2, 4, 8][rng.below(4)].min(len);
                let at = rng.below(len - width + 1);
                let value = INTERESTING[rng.below(INTERESTING.len())].to_le_bytes();
                data[at..at + width].copy_from_slice(&value[..width]);
            }
            3 => {
                // Small steps of a length or count field.
                let width = [1, 2, 4, 8][rng.below(4)].min(len);
                let at = rng.below(len - width + 1);
                let mut word = [0u8; 8];
                word[..width].copy_from_slice(&data[at..at + width]);
                let delta = 1 + rng.below(16) as u64;
                let value = if rng.below(2) == 0 {
                    u64::from_le_bytes(word).wrapping_add(delta)
                } else {
                    u64::from_le_bytes(word).wrapping_sub(delta)
                };
                data[at..at + width].copy_from_slice(&value.to_le_bytes()[..width]);
            }
            4 => data.truncate(rng.below(len)),
            5 => {
                let (at, n) = range(len, rng);
                data.drain(at..at + n);
            }
            6 => insert_random(data, rng),
            7 => {
                let (at, n) = range(len, rng);
                let copy = data[at..at + n].to_vec();
                let to = rng.below(len + 1);
                data.splice(to..to, copy);
            }
            _ => {
                let other = &self.seeds[rng.below(self.seeds.len())];
                data.truncate(rng.below(len + 1));
                data.extend_from_slice(&other[rng.below(other.len() + 1)..]);
            }
        }
    }
}

/// A non-empty byte range of a buffer of `len > 0` bytes: (start, length).
fn range(len: usize, rng: &mut Rng) -> (usize, usize) {
    let at = rng.below(len);
    let n = 1 + rng.below((len - at).min(len / 4 + 1));
    (at, n)
}

fn insert_random(data: &mut Vec<u8>, rng: &mut Rng) {
    let at = rng.below(data.len() + 1);
    let bytes: Vec<u8> = (0..1 + rng.below(16)).map(|_| rng.next_u64() as u8).collect();
    data.splice(at..at, bytes);
}

/// Replaces a random number token (a run of `0-9 . e E + -` with a digit in it); false if there is none.
fn replace_number(data: &mut Vec<u8>, rng: &mut Rng) -> bool {
    let numeric = |b: u8| b.is_ascii_digit() || matches!(b, b'.' | b'e' | b'E' | b'+' | b'-');
    let mut tokens = Vec::new();
    let mut i = 0;
    while i < data.len() {
        if !numeric(data[i]) {
            i += 1;
            continue;
        }
        let start = i;
        while i < data.len() && numeric(data[i]) {
            i += 1;
        }
        if data[start..i].iter().any(u8::is_ascii_digit) {
            tokens.push(start..i);
        }
    }
    if tokens.is_empty() {
        return false;
    }
    let token = tokens.swap_remove(rng.below(tokens.len()));
    let number = EXTREME_NUMBERS[rng.below(EXTREME_NUMBERS.len())];
    data.splice(token, number.bytes());
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mutants(seeds: &[&[u8]], text: bool, seed: u64, n: usize) -> Vec<Vec<u8>> {
        let m = Mutator::new(seeds.iter().map(|s| s.to_vec()).collect(), text);
        let mut rng = Rng::new(seed);
        (0..n).map(|_| m.mutant(&mut rng)).collect()
    }

    const SEED: &[u8] = b"FIELDS x y z\nSIZE 4 4 4\nWIDTH 12\nPOINTS 12\nDATA binary\n\x00\x01\x02\x03\x04\x05\x06\x07";

    #[test]
    fn mutants_are_determined_by_the_seed() {
        assert_eq!(mutants(&[SEED], true, 7, 200), mutants(&[SEED], true, 7, 200));
        assert_ne!(mutants(&[SEED], true, 7, 200), mutants(&[SEED], true, 8, 200));
        assert_eq!(Rng::new(1).next_u64(), Rng::new(1).next_u64());
    }

    #[test]
    fn every_mutant_differs_from_the_seeds_and_stays_bounded() {
        for m in mutants(&[SEED, b""], false, 3, 2000) {
            assert!(m != SEED && !m.is_empty(), "{m:?} is a seed");
            assert!(m.len() <= 2 * SEED.len() + 64, "{} bytes", m.len());
        }
    }

    #[test]
    fn truncation_deletion_insertion_and_splicing_happen() {
        let all = mutants(&[SEED, b"0123456789"], false, 5, 2000);
        let is_prefix = |m: &Vec<u8>| m.len() < SEED.len() && SEED.starts_with(m);
        assert!(all.iter().filter(|m| is_prefix(m)).count() > 20, "too few truncations");
        assert!(all.iter().any(|m| m.len() > SEED.len()), "nothing grew");
        let spliced = all.iter().any(|m| m.starts_with(b"FIELDS") && m.ends_with(b"789") && m.len() < SEED.len());
        assert!(spliced, "no splice of the two seeds");
        let interesting = all.iter().any(|m| m.windows(4).any(|w| w == [0xff; 4]));
        assert!(interesting, "no 0xffffffff written");
    }

    #[test]
    fn text_mutants_get_extreme_numbers() {
        let all = mutants(&[b"resolution: 0.1\nblock_depth: 3\n"], true, 11, 500);
        let text: Vec<String> = all.iter().map(|m| String::from_utf8_lossy(m).into_owned()).collect();
        for extreme in ["1e30", "nan", "99999999999", "-1"] {
            assert!(text.iter().any(|t| t.contains(extreme)), "no {extreme} in any mutant");
        }
        assert!(text.iter().any(|t| t.starts_with("resolution: 0.1\nblock_depth: ") && !t.contains(" 3\n")));
        assert!(!replace_number(&mut b"no digits here".to_vec(), &mut Rng::new(1)));
    }
}
