//! Sealed cursors: the state a plan continues from, encrypted and
//! authenticated so that any replica holding the key can continue it, while a
//! captured robot or gateway learns nothing from it (not the seed, not the
//! plan), and cannot move it to another robot or alter it.
//!
//! A cursor is `base64url(header ‖ nonce ‖ ciphertext)` with
//! `header = version (1 byte) ‖ key id (4, big-endian) ‖ expiry (8,
//! big-endian Unix seconds, 0 for none)`, sealed with XChaCha20-Poly1305.
//! The associated data is `"patrol/cursor/v1" ‖ header ‖ robot id`, so a
//! cursor opens only for the robot it was sealed for and its expiry cannot be
//! edited. The 24-byte nonce is synthetic: `HMAC-SHA-256(nonce key, aad ‖
//! payload)` truncated, with the nonce key derived from the sealing key. The
//! same state therefore always seals to the same cursor (the service's
//! responses are reproducible byte for byte), and two different states never
//! share a nonce.

use std::collections::BTreeMap;
use std::time::{SystemTime, UNIX_EPOCH};

use base64::Engine as _;
use base64::engine::general_purpose::URL_SAFE_NO_PAD;
use chacha20poly1305::aead::{Aead, AeadInPlace, KeyInit, Payload};
use chacha20poly1305::{XChaCha20Poly1305, XNonce};
use hmac::{Hmac, Mac};
use sha2::{Digest, Sha256};
use thiserror::Error;

const VERSION: u8 = 1;
const HEADER_LEN: usize = 1 + 4 + 8;
const NONCE_LEN: usize = 24;
const TAG_LEN: usize = 16;
const AAD_PREFIX: &[u8] = b"patrol/cursor/v1";

/// Longest accepted cursor text, in bytes; longer ones are refused unread.
pub const MAX_CURSOR_LEN: usize = 1 << 20;

/// Longest accepted robot id, in bytes.
pub const MAX_ROBOT_ID_LEN: usize = 128;

/// Why a cursor could not be sealed or opened.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum CursorError {
    /// Not base64url, too short, too long or of an unknown version.
    #[error("cursor is malformed: {0}")]
    Malformed(&'static str),
    /// Sealed with a key this replica does not hold.
    #[error("cursor was sealed with key {0}, which this service does not hold")]
    UnknownKey(u32),
    /// Past its expiry.
    #[error("cursor expired at {expired_at} (Unix seconds)")]
    Expired {
        /// When it expired, Unix seconds.
        expired_at: u64,
    },
    /// Authentication failed: altered, sealed for another robot, or sealed
    /// with other key bytes under the same key id (a replica configured
    /// with a different key).
    #[error(
        "cursor does not authenticate: it was altered, belongs to another robot, or was sealed with a different key under the same key id"
    )]
    Forged,
    /// The robot id is empty or too long.
    #[error("robot_id must be 1 to {MAX_ROBOT_ID_LEN} bytes long, got {0}")]
    InvalidRobotId(usize),
}

/// Why a key ring could not be built.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum KeyRingError {
    /// A key entry is not `ID:BASE64KEY` with a 32-byte key.
    #[error(
        "cursor key {index} is malformed: expected ID:KEY with ID an integer and KEY 32 bytes in base64: {reason}"
    )]
    Malformed {
        /// Position of the entry in the list.
        index: usize,
        /// What is wrong.
        reason: &'static str,
    },
    /// Two entries share an id.
    #[error("cursor key id {0} is given twice")]
    DuplicateId(u32),
}

struct Key {
    aead: XChaCha20Poly1305,
    /// HMAC-SHA-256 keyed with the nonce key, cloned for every seal rather
    /// than keyed again.
    nonce_mac: Hmac<Sha256>,
}

/// The cursor keys of a replica: the newest (largest id) seals, every one
/// opens, so keys rotate by adding a new id to every replica, then removing
/// the old one once its cursors have expired.
pub struct KeyRing {
    keys: BTreeMap<u32, Key>,
    sealing_id: u32,
    ttl_seconds: Option<u64>,
}

impl std::fmt::Debug for KeyRing {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("KeyRing")
            .field("key_ids", &self.keys.keys().collect::<Vec<_>>())
            .field("sealing_id", &self.sealing_id)
            .field("ttl_seconds", &self.ttl_seconds)
            .finish()
    }
}

impl KeyRing {
    /// A key ring from `(id, 32-byte key)` pairs; `ttl_seconds` sets the
    /// expiry of sealed cursors (none when `None`). At least one key.
    pub fn new(keys: Vec<(u32, [u8; 32])>, ttl_seconds: Option<u64>) -> Result<Self, KeyRingError> {
        let mut ring = BTreeMap::new();
        for (id, secret) in keys {
            let nonce_key: [u8; 32] = Sha256::new()
                .chain_update(b"patrol/cursor/nonce-key/v1")
                .chain_update(secret)
                .finalize()
                .into();
            let key = Key {
                aead: XChaCha20Poly1305::new(&secret.into()),
                nonce_mac: <Hmac<Sha256> as Mac>::new_from_slice(&nonce_key)
                    .expect("HMAC takes any key length"),
            };
            if ring.insert(id, key).is_some() {
                return Err(KeyRingError::DuplicateId(id));
            }
        }
        let sealing_id = *ring.keys().next_back().ok_or(KeyRingError::Malformed {
            index: 0,
            reason: "no key given",
        })?;
        Ok(Self {
            keys: ring,
            sealing_id,
            ttl_seconds,
        })
    }

    /// Parses `ID:BASE64KEY` entries (standard or URL-safe base64, padded or
    /// not), as configuration gives them.
    pub fn parse(entries: &[String], ttl_seconds: Option<u64>) -> Result<Self, KeyRingError> {
        let mut keys = Vec::with_capacity(entries.len());
        for (index, entry) in entries.iter().enumerate() {
            let malformed = |reason| KeyRingError::Malformed { index, reason };
            let (id, key) = entry
                .trim()
                .split_once(':')
                .ok_or(malformed("no ':' separator"))?;
            let id: u32 = id
                .trim()
                .parse()
                .map_err(|_| malformed("the id is not an unsigned integer"))?;
            let bytes = decode_base64_key(key.trim()).ok_or(malformed("the key is not base64"))?;
            let secret: [u8; 32] = bytes
                .try_into()
                .map_err(|_| malformed("the key is not 32 bytes long"))?;
            keys.push((id, secret));
        }
        Self::new(keys, ttl_seconds)
    }

    /// A ring with one random key (id 0), for a replica started without
    /// configured keys: its cursors survive neither a restart nor another
    /// replica.
    pub fn ephemeral(ttl_seconds: Option<u64>) -> Self {
        let mut secret = [0u8; 32];
        getrandom::fill(&mut secret).expect("the operating system's random source is available");
        Self::new(vec![(0, secret)], ttl_seconds).expect("one key with a unique id")
    }

    /// The id of the sealing key.
    pub fn sealing_id(&self) -> u32 {
        self.sealing_id
    }

    /// Seals `payload` for `robot_id`, expiring `ttl` after `now` if the ring
    /// has a ttl.
    pub fn seal(
        &self,
        robot_id: &str,
        payload: &[u8],
        now: SystemTime,
    ) -> Result<String, CursorError> {
        self.seal_parts(robot_id, &[payload], now)
    }

    /// Seals the concatenation of `parts` for `robot_id`, exactly as
    /// [`KeyRing::seal`] seals the joined payload, without joining it first:
    /// a stream seals a small header and its plan's bytes for every batch.
    pub fn seal_parts(
        &self,
        robot_id: &str,
        parts: &[&[u8]],
        now: SystemTime,
    ) -> Result<String, CursorError> {
        check_robot_id(robot_id)?;
        let expires_at = match self.ttl_seconds {
            Some(ttl) => unix_seconds(now).saturating_add(ttl),
            None => 0,
        };
        let key = &self.keys[&self.sealing_id];
        let mut header = [0u8; HEADER_LEN];
        header[0] = VERSION;
        header[1..5].copy_from_slice(&self.sealing_id.to_be_bytes());
        header[5..13].copy_from_slice(&expires_at.to_be_bytes());
        let mut aad = [0u8; MAX_AAD_LEN];
        let aad = associated_data(&mut aad, &header, robot_id);
        let mut mac = key.nonce_mac.clone();
        mac.update(aad);
        for part in parts {
            mac.update(part);
        }
        let synthetic = mac.finalize().into_bytes();
        let nonce = XNonce::from_slice(&synthetic[..NONCE_LEN]);
        // header ‖ nonce ‖ payload, the payload then encrypted in place and
        // followed by its tag: the layout `Aead::encrypt` gives.
        let payload_len: usize = parts.iter().map(|p| p.len()).sum();
        let mut bytes = Vec::with_capacity(HEADER_LEN + NONCE_LEN + payload_len + TAG_LEN);
        bytes.extend_from_slice(&header);
        bytes.extend_from_slice(nonce);
        for part in parts {
            bytes.extend_from_slice(part);
        }
        let tag = key
            .aead
            .encrypt_in_place_detached(nonce, aad, &mut bytes[HEADER_LEN + NONCE_LEN..])
            .expect("XChaCha20-Poly1305 encrypts any payload that fits in memory");
        bytes.extend_from_slice(&tag);
        Ok(URL_SAFE_NO_PAD.encode(bytes))
    }

    /// Opens a cursor sealed for `robot_id`, checking expiry against `now`.
    pub fn open(
        &self,
        robot_id: &str,
        cursor: &str,
        now: SystemTime,
    ) -> Result<Vec<u8>, CursorError> {
        check_robot_id(robot_id)?;
        if cursor.len() > MAX_CURSOR_LEN {
            return Err(CursorError::Malformed(
                "longer than the largest cursor this service seals",
            ));
        }
        let bytes = URL_SAFE_NO_PAD
            .decode(cursor.trim())
            .map_err(|_| CursorError::Malformed("not base64url without padding"))?;
        if bytes.len() < HEADER_LEN + NONCE_LEN + TAG_LEN {
            return Err(CursorError::Malformed("too short"));
        }
        let (header, rest) = bytes.split_at(HEADER_LEN);
        if header[0] != VERSION {
            return Err(CursorError::Malformed("unknown version"));
        }
        let key_id = u32::from_be_bytes(header[1..5].try_into().expect("4 bytes"));
        let expires_at = u64::from_be_bytes(header[5..13].try_into().expect("8 bytes"));
        let key = self
            .keys
            .get(&key_id)
            .ok_or(CursorError::UnknownKey(key_id))?;
        let (nonce, ciphertext) = rest.split_at(NONCE_LEN);
        let mut aad = [0u8; MAX_AAD_LEN];
        let aad = associated_data(&mut aad, header, robot_id);
        let payload = key
            .aead
            .decrypt(
                XNonce::from_slice(nonce),
                Payload {
                    msg: ciphertext,
                    aad,
                },
            )
            .map_err(|_| CursorError::Forged)?;
        // Checked after authentication, so an edited expiry reads as forged.
        if expires_at != 0 && unix_seconds(now) >= expires_at {
            return Err(CursorError::Expired {
                expired_at: expires_at,
            });
        }
        Ok(payload)
    }
}

/// Longest associated data: the prefix, a header and the longest robot id.
const MAX_AAD_LEN: usize = AAD_PREFIX.len() + HEADER_LEN + MAX_ROBOT_ID_LEN;

/// Writes `prefix ‖ header ‖ robot id` into `buffer` and returns it; the
/// robot id has been checked to be at most [`MAX_ROBOT_ID_LEN`] bytes.
fn associated_data<'a>(
    buffer: &'a mut [u8; MAX_AAD_LEN],
    header: &[u8],
    robot_id: &str,
) -> &'a [u8] {
    let parts = [AAD_PREFIX, header, robot_id.as_bytes()];
    let mut len = 0;
    for part in parts {
        buffer[len..len + part.len()].copy_from_slice(part);
        len += part.len();
    }
    &buffer[..len]
}

fn check_robot_id(robot_id: &str) -> Result<(), CursorError> {
    if robot_id.is_empty() || robot_id.len() > MAX_ROBOT_ID_LEN {
        Err(CursorError::InvalidRobotId(robot_id.len()))
    } else {
        Ok(())
    }
}

fn unix_seconds(t: SystemTime) -> u64 {
    t.duration_since(UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0)
}

fn decode_base64_key(text: &str) -> Option<Vec<u8>> {
    use base64::engine::general_purpose::{STANDARD, STANDARD_NO_PAD, URL_SAFE};
    [&STANDARD, &STANDARD_NO_PAD, &URL_SAFE, &URL_SAFE_NO_PAD]
        .iter()
        .find_map(|engine| engine.decode(text).ok())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    fn ring(ids: &[u32], ttl: Option<u64>) -> KeyRing {
        KeyRing::new(
            ids.iter().map(|&id| (id, [id as u8 + 1; 32])).collect(),
            ttl,
        )
        .unwrap()
    }

    fn now() -> SystemTime {
        UNIX_EPOCH + Duration::from_secs(1_800_000_000)
    }

    #[test]
    fn round_trip_and_determinism() {
        let r = ring(&[1], None);
        let c = r.seal("robot-1", b"state", now()).unwrap();
        assert_eq!(r.open("robot-1", &c, now()).unwrap(), b"state");
        assert_eq!(c, r.seal("robot-1", b"state", now()).unwrap());
        assert_ne!(c, r.seal("robot-1", b"other", now()).unwrap());
        assert!(!c.contains("state"));
    }

    /// The exact text of a sealed cursor, so that a change to how cursors
    /// are sealed cannot change what replicas already hold.
    #[test]
    fn sealed_text_is_pinned() {
        let r = ring(&[7], None);
        let c = r.seal("robot-1", b"a pinned payload", now()).unwrap();
        assert_eq!(
            c,
            "AQAAAAcAAAAAAAAAAH1cqFu_hqjdjsTMVZPqB49e8rnjdyrdd-sqwGnqDYSxmgRESe5rrdWiyZN9fWAUbogL--peJq3f"
        );
        let expiring = ring(&[7], Some(60));
        let c = expiring
            .seal("robot-1", b"a pinned payload", now())
            .unwrap();
        assert_eq!(
            c,
            "AQAAAAcAAAAAa0nSPCcQPrg_cMNgfPVWWn2bZua6rtyOhEsrGQ-QXKeClguAckAooSJE1w-T78PXHnduczK0PUq16fal"
        );
    }

    #[test]
    fn another_robot_cannot_open_it() {
        let r = ring(&[1], None);
        let c = r.seal("robot-1", b"state", now()).unwrap();
        assert_eq!(r.open("robot-2", &c, now()), Err(CursorError::Forged));
    }

    #[test]
    fn every_altered_byte_is_detected() {
        let r = ring(&[1], Some(60));
        let c = r.seal("robot-1", b"some state", now()).unwrap();
        let bytes = URL_SAFE_NO_PAD.decode(&c).unwrap();
        for i in 0..bytes.len() {
            let mut tampered = bytes.clone();
            tampered[i] ^= 0x01;
            let err = r
                .open("robot-1", &URL_SAFE_NO_PAD.encode(&tampered), now())
                .unwrap_err();
            assert!(
                matches!(
                    err,
                    CursorError::Forged | CursorError::UnknownKey(_) | CursorError::Malformed(_)
                ),
                "byte {i}: {err:?}"
            );
        }
    }

    #[test]
    fn expiry_is_enforced() {
        let r = ring(&[1], Some(60));
        let c = r.seal("robot-1", b"s", now()).unwrap();
        assert!(
            r.open("robot-1", &c, now() + Duration::from_secs(59))
                .is_ok()
        );
        assert_eq!(
            r.open("robot-1", &c, now() + Duration::from_secs(60)),
            Err(CursorError::Expired {
                expired_at: 1_800_000_060
            })
        );
    }

    #[test]
    fn rotation_newest_seals_all_open() {
        let old = ring(&[1], None);
        let rotated = ring(&[1, 2], None);
        let new_only = ring(&[2], None);
        let c_old = old.seal("r", b"s", now()).unwrap();
        assert_eq!(rotated.sealing_id(), 2);
        assert_eq!(rotated.open("r", &c_old, now()).unwrap(), b"s");
        let c_new = rotated.seal("r", b"s", now()).unwrap();
        assert_eq!(new_only.open("r", &c_new, now()).unwrap(), b"s");
        assert_eq!(
            new_only.open("r", &c_old, now()),
            Err(CursorError::UnknownKey(1))
        );
    }

    #[test]
    fn garbage_is_malformed() {
        let r = ring(&[1], None);
        for junk in ["", "!!!", "AAAA", &"A".repeat(MAX_CURSOR_LEN + 1)] {
            assert!(
                matches!(r.open("r", junk, now()), Err(CursorError::Malformed(_))),
                "{junk:.10}"
            );
        }
        assert_eq!(
            r.open("", "AAAA", now()),
            Err(CursorError::InvalidRobotId(0))
        );
    }

    #[test]
    fn ephemeral_rings_do_not_open_each_others_cursors() {
        let (a, b) = (KeyRing::ephemeral(None), KeyRing::ephemeral(None));
        let c = a.seal("r", b"s", now()).unwrap();
        assert_eq!(a.open("r", &c, now()).unwrap(), b"s");
        assert_eq!(b.open("r", &c, now()), Err(CursorError::Forged));
    }

    #[test]
    fn configured_keys_parse() {
        let key = base64::engine::general_purpose::STANDARD.encode([7u8; 32]);
        let ring = KeyRing::parse(&[format!("3:{key}"), format!("10:{key}")], None).unwrap();
        assert_eq!(ring.sealing_id(), 10);
        assert!(matches!(
            KeyRing::parse(&["3".into()], None),
            Err(KeyRingError::Malformed { index: 0, .. })
        ));
        assert!(matches!(
            KeyRing::parse(&[format!("1:{key}"), "2:c2hvcnQ=".into()], None),
            Err(KeyRingError::Malformed { index: 1, .. })
        ));
        assert_eq!(
            KeyRing::parse(&[format!("1:{key}"), format!("1:{key}")], None).unwrap_err(),
            KeyRingError::DuplicateId(1)
        );
    }
}
