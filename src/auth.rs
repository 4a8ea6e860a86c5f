//! API keys: `Authorization: Bearer KEY` on HTTP, the `authorization`
//! metadata (`Bearer KEY`) on gRPC.
//!
//! Keys come from the `api_keys` setting (comma-separated) and from the file
//! named by `api_keys_file` (one key a line; blank lines and lines starting
//! with `#` are skipped). With no key configured, authentication is off.
//! Presented keys are compared by their SHA-256 digests in constant time, so
//! neither the comparison's duration nor an early exit reveals how much of a
//! key matched.

use sha2::{Digest, Sha256};
use subtle::ConstantTimeEq as _;

use crate::config::Config;

/// The accepted keys, as digests.
#[derive(Clone)]
pub struct ApiKeys {
    digests: Vec<[u8; 32]>,
}

impl std::fmt::Debug for ApiKeys {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ApiKeys")
            .field("keys", &self.digests.len())
            .finish()
    }
}

impl ApiKeys {
    /// The keys configured, `Ok(None)` when there are none (authentication
    /// off).
    ///
    /// # Errors
    /// When `api_keys_file` cannot be read.
    pub fn from_config(config: &Config) -> Result<Option<Self>, String> {
        let mut keys: Vec<String> = config
            .api_keys
            .expose()
            .split(',')
            .map(str::trim)
            .filter(|k| !k.is_empty())
            .map(str::to_owned)
            .collect();
        if !config.api_keys_file.is_empty() {
            let text = std::fs::read_to_string(&config.api_keys_file)
                .map_err(|e| format!("reading api_keys_file {}: {e}", config.api_keys_file))?;
            keys.extend(
                text.lines()
                    .map(str::trim)
                    .filter(|l| !l.is_empty() && !l.starts_with('#'))
                    .map(str::to_owned),
            );
        }
        if keys.is_empty() {
            return Ok(None);
        }
        Ok(Some(Self {
            digests: keys.iter().map(|k| digest(k)).collect(),
        }))
    }

    /// Whether an `Authorization` value (`Bearer KEY`) carries an accepted
    /// key.
    pub fn accepts_authorization(&self, authorization: Option<&[u8]>) -> bool {
        let Some(value) = authorization.and_then(|v| std::str::from_utf8(v).ok()) else {
            return false;
        };
        let Some((scheme, key)) = value.trim().split_once(' ') else {
            return false;
        };
        if !scheme.eq_ignore_ascii_case("bearer") {
            return false;
        }
        let presented = digest(key.trim());
        // Every key is compared, whatever matched before.
        let mut accepted = subtle::Choice::from(0);
        for d in &self.digests {
            accepted |= d.ct_eq(&presented);
        }
        accepted.into()
    }
}

fn digest(key: &str) -> [u8; 32] {
    Sha256::digest(key.as_bytes()).into()
}

/// Paths reachable without a key when `auth_exempt_health` is set.
pub const EXEMPT_PATHS: &[&str] = &["/healthz", "/readyz", "/metrics"];

#[cfg(test)]
mod tests {
    use super::*;

    fn keys(list: &str) -> ApiKeys {
        let config = Config {
            api_keys: list.parse().unwrap(),
            ..Config::default()
        };
        ApiKeys::from_config(&config).unwrap().unwrap()
    }

    #[test]
    fn bearer_keys_are_checked() {
        let k = keys("alpha, beta");
        assert!(k.accepts_authorization(Some(b"Bearer alpha")));
        assert!(k.accepts_authorization(Some(b"bearer beta")));
        assert!(!k.accepts_authorization(Some(b"Bearer gamma")));
        assert!(!k.accepts_authorization(Some(b"Basic alpha")));
        assert!(!k.accepts_authorization(Some(b"alpha")));
        assert!(!k.accepts_authorization(None));
        assert!(!k.accepts_authorization(Some(&[0xff, 0xfe])));
    }

    #[test]
    fn no_keys_means_no_authentication() {
        assert!(ApiKeys::from_config(&Config::default()).unwrap().is_none());
    }

    #[test]
    fn keys_file_lines_are_read() {
        let path = std::env::temp_dir().join(format!("patrol-keys-{}", std::process::id()));
        std::fs::write(&path, "# fleet gateway\nkey-one\n\n  key-two  \n").unwrap();
        let config = Config {
            api_keys_file: path.display().to_string(),
            ..Config::default()
        };
        let k = ApiKeys::from_config(&config).unwrap().unwrap();
        assert!(k.accepts_authorization(Some(b"Bearer key-two")));
        assert!(!k.accepts_authorization(Some(b"Bearer # fleet gateway")));
        std::fs::remove_file(&path).unwrap();
        let missing = Config {
            api_keys_file: "/nonexistent/patrol-keys".into(),
            ..Config::default()
        };
        assert!(ApiKeys::from_config(&missing).is_err());
    }
}
