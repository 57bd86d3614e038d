//! Secrets: session ids, CSRF tokens and API tokens, made from the system's random source,
//! hashed with SHA-256 for storage, compared in constant time, and never printed: a
//! [`Secret`] formats as `[redacted]`, so no log line can show one by accident.

use sha2::{Digest, Sha256};

/// The random bytes in a session id, a CSRF token and an API token.
const SECRET_BYTES: usize = 32;

/// A secret value. Its `Debug` hides it; [`Secret::expose`] is the one way to read it.
#[derive(Clone, PartialEq, Eq)]
pub(crate) struct Secret(String);

impl Secret {
    /// `prefix` followed by 32 random bytes in hex.
    pub(crate) fn random(prefix: &str) -> Result<Secret, getrandom::Error> {
        let mut bytes = [0u8; SECRET_BYTES];
        getrandom::fill(&mut bytes)?;
        Ok(Secret(format!("{prefix}{}", hex(&bytes))))
    }

    pub(crate) fn new(value: String) -> Secret {
        Secret(value)
    }

    pub(crate) fn expose(&self) -> &str {
        &self.0
    }

    /// The SHA-256 of the secret in hex: what the database keeps.
    pub(crate) fn hash(&self) -> String {
        hex(&Sha256::digest(self.0.as_bytes()))
    }

    /// Whether `other` is this secret, in time that does not depend on where they differ.
    pub(crate) fn matches(&self, other: &str) -> bool {
        let (a, b) = (self.0.as_bytes(), other.as_bytes());
        a.len() == b.len() && a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
    }
}

impl std::fmt::Debug for Secret {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("[redacted]")
    }
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn secrets_are_random_hashed_compared_and_never_printed() {
        let a = Secret::random("wrmr_").unwrap();
        let b = Secret::random("wrmr_").unwrap();
        assert_ne!(a, b);
        assert_eq!(a.expose().len(), 5 + 2 * SECRET_BYTES);
        assert!(a.matches(a.expose()) && !a.matches(b.expose()) && !a.matches("wrmr_"));
        assert_eq!(
            Secret::new("abc".into()).hash(),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
        assert_eq!(format!("{a:?}"), "[redacted]");
    }
}
