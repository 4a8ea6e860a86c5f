//! Named chaos secrets: what `chaos.seed.secret_ref` refers to.
//!
//! A request may send its keyed-mode secret inline (`chaos.seed.secret`) or
//! name one the service holds (`chaos.seed.secret_ref`), so that the secret
//! never travels with each request nor sits in a client's request log, and a
//! sealed cursor carries only the name. Secrets come from the
//! `chaos_secrets` setting (comma-separated `NAME:HEX`) and the file named by
//! `chaos_secrets_file` (one `NAME:HEX` a line; blank lines and lines
//! starting with `#` are skipped). Names are 1 to 64 characters of ASCII
//! letters, digits, `-`, `_`, `.` and `/`; secrets are 32 to 128 hex digits
//! ([`patrol_core::keyed::ChaosSecret::from_hex`]). Neither `Debug` nor any
//! error shows a secret.

use std::collections::BTreeMap;

use patrol_core::keyed::ChaosSecret;

use crate::config::Config;

/// Longest secret name, in bytes.
pub const MAX_SECRET_NAME_LEN: usize = 64;

/// The chaos secrets a service holds, by name.
#[derive(Clone, Default)]
pub struct ChaosSecrets {
    by_name: BTreeMap<String, ChaosSecret>,
}

impl std::fmt::Debug for ChaosSecrets {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ChaosSecrets")
            .field("names", &self.by_name.keys().collect::<Vec<_>>())
            .finish()
    }
}

impl ChaosSecrets {
    /// The secrets configured (none when neither setting is set).
    ///
    /// # Errors
    /// A message naming the setting and the entry (by position and name,
    /// never the secret) that is malformed, repeated or unreadable.
    pub fn from_config(config: &Config) -> Result<Self, String> {
        let mut secrets = Self::default();
        for (i, entry) in config
            .chaos_secrets
            .expose()
            .split(',')
            .map(str::trim)
            .filter(|e| !e.is_empty())
            .enumerate()
        {
            secrets
                .add(entry)
                .map_err(|e| format!("chaos_secrets entry {}: {e}", i + 1))?;
        }
        if !config.chaos_secrets_file.is_empty() {
            let path = &config.chaos_secrets_file;
            let text = std::fs::read_to_string(path)
                .map_err(|e| format!("chaos_secrets_file {path}: cannot be read: {e}"))?;
            for (i, line) in text.lines().enumerate() {
                let line = line.trim();
                if line.is_empty() || line.starts_with('#') {
                    continue;
                }
                secrets
                    .add(line)
                    .map_err(|e| format!("chaos_secrets_file {path} line {}: {e}", i + 1))?;
            }
        }
        Ok(secrets)
    }

    /// Adds one `NAME:HEX` entry.
    fn add(&mut self, entry: &str) -> Result<(), String> {
        let Some((name, hex)) = entry.split_once(':') else {
            return Err("expected NAME:HEX".into());
        };
        let name = name.trim();
        check_name(name)?;
        let secret = ChaosSecret::from_hex(hex.trim())
            .map_err(|e| format!("the secret named `{name}` is refused: {e}"))?;
        if self.by_name.insert(name.to_owned(), secret).is_some() {
            return Err(format!("the name `{name}` is given twice"));
        }
        Ok(())
    }

    /// The secret named `name`.
    pub fn get(&self, name: &str) -> Option<&ChaosSecret> {
        self.by_name.get(name)
    }

    /// How many secrets are held.
    pub fn len(&self) -> usize {
        self.by_name.len()
    }

    /// Whether none is held.
    pub fn is_empty(&self) -> bool {
        self.by_name.is_empty()
    }
}

/// Whether `name` is a valid secret name.
///
/// # Errors
/// What is wrong with it.
pub fn check_name(name: &str) -> Result<(), String> {
    let valid_char = |c: char| c.is_ascii_alphanumeric() || "-_./".contains(c);
    if name.is_empty() || name.len() > MAX_SECRET_NAME_LEN || !name.chars().all(valid_char) {
        return Err(format!(
            "a secret name is 1 to {MAX_SECRET_NAME_LEN} characters of ASCII letters, digits, \
             `-`, `_`, `.` and `/`"
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Secret;

    const A: &str = "3f8e1c9a7b5d2e4f6a8c0b1d3e5f7a9c2b4d6e8f0a1c3e5b7d9f1a2c4e6b8d0f";
    const B: &str = "c4a1e7f3b9d5028e6a4c1f7b3d9e5a2c";

    fn config(list: &str, file: &str) -> Config {
        Config {
            chaos_secrets: list.parse::<Secret>().unwrap(),
            chaos_secrets_file: file.to_owned(),
            ..Config::default()
        }
    }

    #[test]
    fn list_and_file_are_merged() {
        let dir = std::env::temp_dir().join(format!("patrol-secrets-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("secrets");
        std::fs::write(&file, format!("# night shift\n\nfleet/north:{B}\n")).unwrap();
        let secrets =
            ChaosSecrets::from_config(&config(&format!("robot-7:{A}"), file.to_str().unwrap()))
                .unwrap();
        assert_eq!(secrets.len(), 2);
        assert!(secrets.get("robot-7").is_some() && secrets.get("fleet/north").is_some());
        assert!(secrets.get("robot-8").is_none());
        let shown = format!("{secrets:?}");
        assert!(
            shown.contains("robot-7") && !shown.contains(&A[..8]),
            "{shown}"
        );
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn errors_name_the_entry_and_never_the_secret() {
        for (list, needle) in [
            ("robot-7", "entry 1: expected NAME:HEX"),
            (&format!("robot 7:{A}") as &str, "entry 1: a secret name"),
            (
                &format!("a:{A},a:{B}"),
                "entry 2: the name `a` is given twice",
            ),
            ("a:00ff", "entry 1: the secret named `a` is refused"),
        ] {
            let e = ChaosSecrets::from_config(&config(list, "")).unwrap_err();
            assert!(e.contains(needle), "{e}");
            assert!(!e.contains(&A[..8]) && !e.contains(&B[..8]), "{e}");
        }
        let e = ChaosSecrets::from_config(&config("", "/nonexistent/secrets")).unwrap_err();
        assert!(
            e.starts_with("chaos_secrets_file /nonexistent/secrets"),
            "{e}"
        );
    }
}
