//! The configuration, parsed once into the types the service runs on.
//!
//! [`Settings::parse`] checks every setting's range and reads every file
//! the settings name (TLS certificates and keys, API keys, cursor keys,
//! chaos secrets), reporting every problem it finds together, before
//! anything binds a port. Nothing is built twice and nothing falls back:
//! a service either starts with exactly what it was told, or does not
//! start. The one default that is not a setting's value is announced: with
//! no `cursor_keys`, cursors are sealed with a random key, and the log
//! says so.

use std::sync::Arc;

use crate::auth::ApiKeys;
use crate::chaos_secrets::ChaosSecrets;
use crate::config::{Config, ConfigError};
use crate::cursor::KeyRing;
use crate::domain::Limits;
use crate::tls::Tls;

/// What a service runs on: the settings, and the runtime types made from
/// them.
#[derive(Debug)]
pub struct Settings {
    /// The plain settings.
    pub config: Config,
    /// The request limits, with the named chaos secrets.
    pub limits: Limits,
    /// The keys that seal and open cursors.
    pub cursor_keys: KeyRing,
    /// The API keys, when authentication is on.
    pub api_keys: Option<ApiKeys>,
    /// The TLS certificates and verifier, when TLS is on.
    pub tls: Option<Arc<Tls>>,
}

impl Settings {
    /// Parses `config` into the service's runtime types.
    ///
    /// # Errors
    /// Every setting out of range and every file that cannot be used, as
    /// one [`ConfigError`] ([`ConfigError::Several`] when there are more).
    /// No message holds a secret.
    pub fn parse(config: Config) -> Result<Self, ConfigError> {
        let mut errors = Vec::new();
        if let Err(e) = config.validate() {
            match e {
                ConfigError::Several(all) => errors.extend(all),
                one => errors.push(one),
            }
        }
        let api_keys = ApiKeys::from_config(&config).map_err(|e| ConfigError::Invalid {
            name: "api_keys_file",
            value: config.api_keys_file.clone(),
            allowed: e,
        });
        let cursor_keys = config.cursor_key_ring().map_err(|e| ConfigError::Invalid {
            name: "cursor_keys",
            value: "(secret)".into(),
            allowed: e.to_string(),
        });
        let secrets = ChaosSecrets::from_config(&config).map_err(|e| ConfigError::Invalid {
            name: "chaos_secrets",
            value: "(secret)".into(),
            allowed: e,
        });
        let tls = Tls::from_config(&config);
        let (api_keys, cursor_keys, secrets, tls) = match (api_keys, cursor_keys, secrets, tls) {
            (Ok(api_keys), Ok(cursor_keys), Ok(secrets), Ok(tls)) if errors.is_empty() => {
                (api_keys, cursor_keys, secrets, tls)
            }
            (api_keys, cursor_keys, secrets, tls) => {
                errors.extend(
                    [api_keys.err(), cursor_keys.err(), secrets.err(), tls.err()]
                        .into_iter()
                        .flatten(),
                );
                return Err(ConfigError::from_many(errors));
            }
        };
        let cursor_keys = cursor_keys.unwrap_or_else(|| {
            tracing::warn!(
                "no cursor keys configured (PATROL_CURSOR_KEYS): sealing cursors with a random key; \
                 they will not survive a restart nor open on another replica"
            );
            KeyRing::ephemeral(config.cursor_ttl())
        });
        Ok(Self {
            limits: Limits::new(&config, Arc::new(secrets)),
            cursor_keys,
            api_keys,
            tls: tls.map(Arc::new),
            config,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_defaults_parse() {
        let settings = Settings::parse(Config::default()).unwrap();
        assert!(settings.api_keys.is_none());
        assert!(settings.tls.is_none());
        assert_eq!(settings.config, Config::default());
    }

    #[test]
    fn every_problem_is_reported_together_without_secrets() {
        let config = Config {
            body_limit: 1,
            stream_buffer: 0,
            api_keys_file: "/nonexistent/patrol-keys".into(),
            cursor_keys: "1:not-base64-at-all".parse().unwrap(),
            chaos_secrets: "robot:00".parse().unwrap(),
            tls_key: "/nonexistent/key.pem".into(),
            ..Config::default()
        };
        let e = Settings::parse(config).unwrap_err();
        let ConfigError::Several(all) = &e else {
            panic!("several errors expected, got {e}");
        };
        let text = e.to_string();
        for name in [
            "body_limit",
            "stream_buffer",
            "api_keys_file",
            "cursor_keys",
            "chaos_secrets",
            "tls_cert",
        ] {
            assert!(text.contains(name), "{name} is named in\n{text}");
        }
        assert_eq!(all.len(), 6, "{text}");
        assert!(!text.contains("not-base64-at-all"), "{text}");
    }
}
