//! API tokens: the roles a token may carry, how tokens are made and how they are kept.
//!
//! A token is 256 random bits, shown once; only its SHA-256 is stored, so a copy of the
//! database does not hand out working tokens. Which routes each role may use is the API's
//! business (`api::access`); this module knows nothing of HTTP.

use rand::RngCore;
use rand::rngs::OsRng;
use sha2::{Digest, Sha256};

/// Random bytes in a token: 256 bits, beyond guessing.
pub const TOKEN_BYTES: usize = 32;
/// Marks a tagsight token, so a leaked one is recognisable in logs and secret scanners.
pub const TOKEN_PREFIX: &str = "tsk_";

/// What a token may do; the route table in `api::access` says where.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Role {
    /// Everything.
    Admin,
    /// Sites, readers, survey, cameras, objects, detectors and devices.
    Installer,
    /// Posts readings, frames and webhooks for its own site only.
    Device,
    /// Reads sites, objects and locations, and streams them.
    Viewer,
    /// Reads /metrics only.
    Metrics,
}

impl Role {
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Admin => "admin",
            Self::Installer => "installer",
            Self::Device => "device",
            Self::Viewer => "viewer",
            Self::Metrics => "metrics",
        }
    }
}

/// A fresh token: the prefix and 64 hex digits of OS randomness.
pub fn generate_token() -> String {
    let mut bytes = [0u8; TOKEN_BYTES];
    OsRng.fill_bytes(&mut bytes);
    format!("{TOKEN_PREFIX}{}", hex::encode(bytes))
}

/// What the database keeps of a token: its SHA-256 in hex. A fast hash is enough because the
/// token is 256 random bits, not a password someone chose.
pub fn token_hash(token: &str) -> String {
    hex::encode(Sha256::digest(token.as_bytes()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tokens_are_distinct_prefixed_and_long() {
        let (a, b) = (generate_token(), generate_token());
        assert_ne!(a, b);
        assert!(a.starts_with(TOKEN_PREFIX));
        assert_eq!(a.len(), TOKEN_PREFIX.len() + 2 * TOKEN_BYTES);
    }

    #[test]
    fn the_hash_is_sha256_hex() {
        assert_eq!(
            token_hash("abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
        assert_ne!(token_hash("tsk_a"), token_hash("tsk_b"));
    }
}
