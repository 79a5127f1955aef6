//! EPCs as one spelling: readers, exports and people write the same tag as `303435fc…`,
//! `303435FC…` or `3034-35FC-…`, and every boundary maps them to upper-case hex so that they
//! match.

use thiserror::Error;

/// The longest EPC we accept, in hex digits: EPC-96 is 24, the longest Gen2 EPC 124.
pub const MAX_EPC_HEX_DIGITS: usize = 128;

#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum InvalidEpc {
    #[error("an EPC needs at least one hex digit")]
    Empty,
    #[error("an EPC has at most {MAX_EPC_HEX_DIGITS} hex digits, got {0}")]
    TooLong(usize),
    #[error(
        "an EPC is hex digits (0-9, A-F), optionally grouped by '-', ':' or spaces; {0:?} is not"
    )]
    NotHex(char),
}

/// Whether `c` may group the digits of an EPC (stripped, never part of it).
fn is_separator(c: char) -> bool {
    matches!(c, '-' | ':' | ' ' | '\t')
}

/// The canonical spelling of an EPC: upper-case hex digits with every separator removed.
pub fn normalize_epc(raw: &str) -> Result<String, InvalidEpc> {
    let mut epc = String::with_capacity(raw.len());
    for c in raw.trim().chars().filter(|&c| !is_separator(c)) {
        if !c.is_ascii_hexdigit() {
            return Err(InvalidEpc::NotHex(c));
        }
        epc.push(c.to_ascii_uppercase());
    }
    match epc.len() {
        0 => Err(InvalidEpc::Empty),
        n if n > MAX_EPC_HEX_DIGITS => Err(InvalidEpc::TooLong(n)),
        _ => Ok(epc),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_spelling_of_a_tag_is_one_epc() {
        let canonical = "303435FC8803D056D15B963F";
        for spelling in [
            "303435fc8803d056d15b963f",
            "303435FC8803D056D15B963F",
            " 303435fc8803d056d15b963f\t",
            "3034-35FC-8803-D056-D15B-963F",
            "30:34:35:fc:88:03:d0:56:d1:5b:96:3f",
            "3034 35fc 8803 d056 d15b 963f",
        ] {
            assert_eq!(normalize_epc(spelling).unwrap(), canonical, "{spelling:?}");
        }
    }

    #[test]
    fn non_hex_empty_and_long_epcs_are_refused() {
        assert_eq!(normalize_epc("E280G1"), Err(InvalidEpc::NotHex('G')));
        assert_eq!(normalize_epc("tag.1"), Err(InvalidEpc::NotHex('t')));
        assert_eq!(normalize_epc(""), Err(InvalidEpc::Empty));
        assert_eq!(normalize_epc(" - : "), Err(InvalidEpc::Empty));
        assert_eq!(
            normalize_epc(&"A".repeat(MAX_EPC_HEX_DIGITS))
                .unwrap()
                .len(),
            128
        );
        assert_eq!(
            normalize_epc(&"a".repeat(MAX_EPC_HEX_DIGITS + 1)),
            Err(InvalidEpc::TooLong(129))
        );
    }
}
