//! Seeds for independent random streams: one run (or site) seed, split by purpose and index
//! with the splitmix64 finaliser, so that every random field or sample has its own stream and
//! neighbouring indices give unrelated seeds.

/// The splitmix64 finaliser (Steele, Lea and Flood 2014): a bijective mix of 64 bits.
pub fn splitmix64(value: u64) -> u64 {
    let mut z = value.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The seed of one random stream: splitmix64 of `seed`, a `purpose` and an `index`.
pub fn stream_seed(seed: u64, purpose: u64, index: u64) -> u64 {
    splitmix64(splitmix64(seed ^ splitmix64(purpose)) ^ index)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix64_reference_values() {
        // The first outputs of the reference splitmix64 generator from state 0 are
        // splitmix64(0), splitmix64(0x9E37...), ...: 0xE220A8397B1DCDAF, 0x6E789E6AA1B965F4.
        assert_eq!(splitmix64(0), 0xE220_A839_7B1D_CDAF);
        assert_eq!(splitmix64(0x9E37_79B9_7F4A_7C15), 0x6E78_9E6A_A1B9_65F4);
    }

    #[test]
    fn streams_differ_by_purpose_and_index() {
        let base = stream_seed(1, 1, 0);
        assert_ne!(base, stream_seed(1, 2, 0));
        assert_ne!(base, stream_seed(1, 1, 1));
        assert_ne!(base, stream_seed(2, 1, 0));
        assert_eq!(base, stream_seed(1, 1, 0));
    }
}
