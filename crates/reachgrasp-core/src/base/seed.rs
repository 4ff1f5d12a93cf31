//! Per-trial seeds derived from (master seed, trial key), independent of thread count and
//! execution order. FNV-1a and SplitMix64 are written out here (a dozen lines) because the
//! derivation must stay bit-identical across Rust and crate versions, which std's hashers
//! do not promise.

/// SplitMix64 finaliser (Steele, Lea & Flood 2014): a bijective 64-bit mixer.
pub fn splitmix64(mut x: u64) -> u64 {
    x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    x ^ (x >> 31)
}

/// 64-bit FNV-1a of `bytes`.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xCBF2_9CE4_8422_2325u64, |h, b| (h ^ *b as u64).wrapping_mul(0x0000_0100_0000_01B3))
}

/// The seed of the trial named `key` under `master`.
pub fn trial_seed(master: u64, key: &str) -> u64 {
    splitmix64(splitmix64(master) ^ fnv1a(key.as_bytes()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeds_are_stable_and_distinct() {
        // Pinned values: changing the derivation would silently change every study's rows.
        assert_eq!(fnv1a(b""), 0xCBF2_9CE4_8422_2325);
        assert_eq!(fnv1a(b"a"), 0xAF63_DC4C_8601_EC8C);
        assert_eq!(splitmix64(0), 0xE220_A839_7B1D_CDAF);
        assert_ne!(trial_seed(1, "a"), trial_seed(1, "b"));
        assert_ne!(trial_seed(1, "a"), trial_seed(2, "a"));
        assert_eq!(trial_seed(7, "block=main;algorithm=rrt-connect;map=3;rep=1"), trial_seed(7, "block=main;algorithm=rrt-connect;map=3;rep=1"));
    }
}
