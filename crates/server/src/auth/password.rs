//! Passwords: the policy (a minimum length) and argon2id hashing, stored as PHC strings
//! (`$argon2id$v=19$m=19456,t=2,p=1$SALT$HASH`). The parameters are OWASP's first choice for
//! argon2id: 19 MiB of memory, 2 passes, 1 lane, a 16-byte random salt and a 32-byte hash;
//! verifying reads them from the stored string, so raising them later keeps old hashes valid.
//!
//! Signing in as a user who does not exist verifies against a dummy hash made with the same
//! parameters, so the answer and the time taken are those of a wrong password.

use std::sync::OnceLock;

use argon2::password_hash::phc::PasswordHash;
use argon2::password_hash::{PasswordHasher, PasswordVerifier};
use argon2::{Algorithm, Argon2, Params, Version};

/// Memory per hash, in KiB.
pub(crate) const MEMORY_KIB: u32 = 19 * 1024;
/// Passes over the memory.
pub(crate) const PASSES: u32 = 2;
/// Lanes.
pub(crate) const LANES: u32 = 1;
/// The shortest password, in characters.
pub(crate) const MIN_CHARS: usize = 10;
/// The longest password, in bytes (hashing is costly enough without megabyte passwords).
pub(crate) const MAX_BYTES: usize = 1024;

/// A password the policy refuses.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum PasswordError {
    TooShort { chars: usize },
    TooLong { bytes: usize },
}

impl std::fmt::Display for PasswordError {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        match self {
            PasswordError::TooShort { chars } => {
                write!(f, "the password has {chars} characters; it needs at least {MIN_CHARS}")
            }
            PasswordError::TooLong { bytes } => {
                write!(f, "the password is {bytes} bytes long; at most {MAX_BYTES} are allowed")
            }
        }
    }
}

/// Refuses a password that is too short or too long.
pub(crate) fn check_policy(password: &str) -> Result<(), PasswordError> {
    let chars = password.chars().count();
    if chars < MIN_CHARS {
        return Err(PasswordError::TooShort { chars });
    }
    if password.len() > MAX_BYTES {
        return Err(PasswordError::TooLong { bytes: password.len() });
    }
    Ok(())
}

fn hasher() -> Argon2<'static> {
    let params = Params::new(MEMORY_KIB, PASSES, LANES, Some(Params::DEFAULT_OUTPUT_LEN))
        .expect("the argon2 parameters are within argon2's bounds");
    Argon2::new(Algorithm::Argon2id, Version::V0x13, params)
}

/// The PHC string of `password` with a fresh random salt. Slow by design: run it off the
/// async threads.
pub(crate) fn hash(password: &str) -> Result<String, argon2::password_hash::Error> {
    let hash: PasswordHash = hasher().hash_password(password.as_bytes())?;
    Ok(hash.to_string())
}

/// Whether `password` matches the stored PHC string; with no stored string (no such user)
/// verifies against a dummy hash and answers `false`, in the same time.
pub(crate) fn verify(password: &str, stored: Option<&str>) -> bool {
    static DUMMY: OnceLock<String> = OnceLock::new();
    if password.len() > MAX_BYTES {
        return false;
    }
    let dummy = DUMMY.get_or_init(|| hash("not the password of anyone").expect("hashing a fixed password works"));
    let matched = hasher().verify_password(password.as_bytes(), stored.unwrap_or(dummy)).is_ok();
    matched && stored.is_some()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hashes_are_argon2id_with_the_documented_parameters() {
        let phc = hash("correct horse battery").unwrap();
        let parsed = PasswordHash::new(&phc).unwrap();
        assert_eq!(parsed.algorithm.as_str(), "argon2id");
        assert_eq!(parsed.version, Some(0x13));
        let params = Params::try_from(&parsed).unwrap();
        assert_eq!((params.m_cost(), params.t_cost(), params.p_cost()), (19456, 2, 1));
        assert!(verify("correct horse battery", Some(&phc)));
        assert!(!verify("correct horse batterx", Some(&phc)));
        assert!(!verify("not the password of anyone", None), "the dummy hash signs no one in");
        assert_ne!(phc, hash("correct horse battery").unwrap(), "each hash has its own salt");
    }

    #[test]
    fn the_policy_names_the_limits() {
        assert_eq!(check_policy("short"), Err(PasswordError::TooShort { chars: 5 }));
        assert_eq!(check_policy("ééééééééé"), Err(PasswordError::TooShort { chars: 9 }), "characters, not bytes");
        assert!(check_policy("ten chars!").is_ok());
        let long = "x".repeat(MAX_BYTES + 1);
        assert_eq!(check_policy(&long), Err(PasswordError::TooLong { bytes: MAX_BYTES + 1 }));
        assert_eq!(
            PasswordError::TooShort { chars: 5 }.to_string(),
            "the password has 5 characters; it needs at least 10"
        );
    }
}
