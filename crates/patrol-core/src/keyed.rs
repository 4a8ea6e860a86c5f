//! Keyed re-seeding: patrols that an observer without the secret cannot
//! forecast past the next epoch boundary.
//!
//! In the paper's mode the seed `h₀` is the only secret, and the map it feeds
//! is public and invertible: one exact waypoint gives away the Hénon state
//! (`h = T⁻¹(W_n − C[n mod p])`), and from there every later waypoint. Keyed
//! mode cuts the orbit into epochs of `m` waypoints. Epoch `j` (waypoints
//! `jm … jm + m − 1`) starts from a point of the attractor derived from a
//! keyed pseudo-random function of (secret, plan identity, j); within an
//! epoch the dynamics are eq. (1) and eq. (13) unchanged. An observer who
//! recovers an epoch's state exactly still forecasts at most to the end of
//! that epoch: `m − (n mod m)` waypoints from index n.
//!
//! # The derivation, for allies reproducing it bit for bit
//!
//! 1. **Plan identity** ([`plan_identity`]): SHA-256 of
//!    `"patrol/plan-identity/v1" ‖ 0x00 ‖ BE64(p) ‖ (BE64(bits(x)) ‖
//!    BE64(bits(y)))` for each contour sample in order `‖ adaptation (1 byte:
//!    0 none, 1 paper, 2 fit) ‖ BE64(bits(d))` (0 for none) `‖ orientation (1
//!    byte: 0 fixed, 1 tangent) ‖ BE64(bits(a)) ‖ BE64(bits(b))`.
//! 2. **Plan key**: `HMAC-SHA-256(secret, "patrol/keyed/v1" ‖ 0x00 ‖ identity
//!    ‖ BE32(m))`, 32 bytes.
//! 3. **Epoch record j**: 16 bytes of the ChaCha20 keystream (RFC 8439)
//!    under the plan key, with nonce `BE32(0) ‖ BE64(j >> 32)`, block counter
//!    `(j mod 2³²) >> 2`, bytes `16·(j mod 4) … 16·(j mod 4) + 15` of the
//!    block.
//! 4. **Candidate**: the record read as two big-endian words; each shifted
//!    right by 11 and times 2⁻⁵³ gives `u`, then `v`, in `[0, 1)`. The
//!    candidate is their image under the bilinear map of the unit square
//!    onto Ω (convex, so the map is one-to-one and lands inside): with
//!    `w_A = (1 − u)·(1 − v)`, `w_B = u·(1 − v)`, `w_C = u·v`,
//!    `w_D = (1 − u)·v`, `x = ((w_A·A.x + w_B·B.x) + w_C·C.x) + w_D·D.x`,
//!    and `y` likewise, evaluated in that order. No candidate is rejected.
//! 5. **Burn-in**: the epoch's state `h_{jm}` is the candidate pushed through
//!    [`BURN_IN_STEPS`] steps of eq. (1) that are never emitted, so the epoch
//!    starts on the attractor, not merely in its basin. Waypoint `jm` is then
//!    `C[jm mod p] + T(H(h_{jm}))`, as in the paper's mode.
//!
//! Nothing about an epoch is stored: the state before any index `n` is
//! `H^{n mod m}(h_{⌊n/m⌋·m})`, at most `m − 1 + BURN_IN_STEPS` map steps
//! away ([`EpochSeeder::state_before`]).

use chacha20::ChaCha20;
use chacha20::cipher::{KeyIvInit, StreamCipher, StreamCipherSeek};
use hmac::{Hmac, Mac};
use sha2::{Digest, Sha256};

use crate::contour::SampledContour;
use crate::error::ChaosError;
use crate::henon::{HenonParams, HenonState};
use crate::trapping;
use crate::vicinity::{Adaptation, Orientation, Vicinity};

/// Fewest bytes in a chaos secret (128 bits).
pub const MIN_SECRET_BYTES: usize = 16;
/// Most bytes in a chaos secret.
pub const MAX_SECRET_BYTES: usize = 64;
/// Largest epoch length `m`, in waypoints.
pub const MAX_RESEED_EVERY: u32 = 4096;
/// The epoch length when a secret is given and `reseed_every` is not.
pub const DEFAULT_RESEED_EVERY: u32 = 16;

/// Unemitted map steps from an epoch's candidate to its first state.
///
/// The attractor pulls nearby points in at the second Lyapunov exponent,
/// λ₂ ≈ −1.6232 per step: after 32 steps a point of Ω (at most about one
/// unit from the attractor) lies within `e^{−1.6232·32}` ≈ 3·10⁻²³ of it,
/// far below the 1.1·10⁻¹⁶ half-ulp of the state, so the epoch's first
/// emitted iterate is already distributed as the attractor's.
pub const BURN_IN_STEPS: u32 = 32;

/// A chaos secret: 16 to 64 random bytes. Its `Debug` never shows it.
#[derive(Clone, Copy, PartialEq, Eq)]
pub struct ChaosSecret {
    bytes: [u8; MAX_SECRET_BYTES],
    len: u8,
}

impl std::fmt::Debug for ChaosSecret {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "ChaosSecret(redacted, {} bytes)", self.len)
    }
}

impl ChaosSecret {
    /// A secret from raw bytes.
    ///
    /// # Errors
    /// [`ChaosError::InvalidSecret`] for fewer than [`MIN_SECRET_BYTES`] or
    /// more than [`MAX_SECRET_BYTES`] bytes, or bytes that look typed rather
    /// than drawn at random: a pattern repeated with a period of 8 bytes or
    /// less (`00…`, `deadbeef…`), or fewer distinct byte values than half
    /// the length (a random secret of 16 bytes has about 15.5, one of 64
    /// about 56; falling below half happens by chance with probability
    /// under 10⁻⁹).
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, ChaosError> {
        if !(MIN_SECRET_BYTES..=MAX_SECRET_BYTES).contains(&bytes.len()) {
            return Err(ChaosError::InvalidSecret(
                "a chaos secret must be 16 to 64 bytes (32 to 128 hex digits); \
                 make one with `openssl rand -hex 32`",
            ));
        }
        let periodic = (1..=8).any(|period| {
            bytes
                .iter()
                .zip(&bytes[period..])
                .all(|(early, late)| early == late)
        });
        let mut seen = [false; 256];
        for &b in bytes {
            seen[b as usize] = true;
        }
        let distinct = seen.iter().filter(|&&s| s).count();
        if periodic || distinct * 2 < bytes.len() {
            return Err(ChaosError::InvalidSecret(
                "this chaos secret looks typed, not random (a repeated pattern or too few \
                 distinct bytes); make one with `openssl rand -hex 32`",
            ));
        }
        let mut stored = [0u8; MAX_SECRET_BYTES];
        stored[..bytes.len()].copy_from_slice(bytes);
        Ok(Self {
            bytes: stored,
            len: bytes.len() as u8,
        })
    }

    /// A secret written as 32 to 128 hex digits (either case).
    ///
    /// # Errors
    /// [`ChaosError::InvalidSecret`] for text that is not an even number of
    /// hex digits in range, and as [`ChaosSecret::from_bytes`].
    ///
    /// # Examples
    /// ```
    /// use patrol_core::keyed::ChaosSecret;
    /// assert!(ChaosSecret::from_hex("9f3c1a7e5b2d4c6f8a0e1b3d5f7a9c2e").is_ok());
    /// assert!(ChaosSecret::from_hex("north-fence/night").is_err());
    /// assert!(ChaosSecret::from_hex(&"ab".repeat(16)).is_err());
    /// ```
    pub fn from_hex(text: &str) -> Result<Self, ChaosError> {
        if !(2 * MIN_SECRET_BYTES..=2 * MAX_SECRET_BYTES).contains(&text.len()) {
            return Err(ChaosError::InvalidSecret(
                "a chaos secret must be 32 to 128 hex digits (16 to 64 bytes); \
                 make one with `openssl rand -hex 32`",
            ));
        }
        if !text.bytes().all(|c| c.is_ascii_hexdigit()) || text.len() % 2 != 0 {
            return Err(ChaosError::InvalidSecret(
                "a chaos secret must be an even number of hex digits (0-9, a-f), not a \
                 passphrase; make one with `openssl rand -hex 32`",
            ));
        }
        let digit = |c: u8| (c as char).to_digit(16).expect("checked hex digit") as u8;
        let bytes: Vec<u8> = text
            .as_bytes()
            .chunks_exact(2)
            .map(|pair| digit(pair[0]) << 4 | digit(pair[1]))
            .collect();
        Self::from_bytes(&bytes)
    }

    /// A secret derived by a keyed function from another (a fleet robot's):
    /// uniformly random to whoever lacks the key, so not checked for typed
    /// patterns.
    pub(crate) fn derived(bytes: [u8; 32]) -> Self {
        let mut stored = [0u8; MAX_SECRET_BYTES];
        stored[..32].copy_from_slice(&bytes);
        Self {
            bytes: stored,
            len: 32,
        }
    }

    /// The secret's bytes.
    pub fn expose(&self) -> &[u8] {
        &self.bytes[..self.len as usize]
    }
}

/// What a keyed plan needs beyond the paper's: the secret and the epoch
/// length `m`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Reseeding {
    secret: ChaosSecret,
    every: u32,
}

impl Reseeding {
    /// Re-seeding every `every` waypoints (1 to [`MAX_RESEED_EVERY`]).
    ///
    /// # Errors
    /// [`ChaosError::ReseedEveryOutOfRange`].
    pub fn new(secret: ChaosSecret, every: u64) -> Result<Self, ChaosError> {
        if !(1..=u64::from(MAX_RESEED_EVERY)).contains(&every) {
            return Err(ChaosError::ReseedEveryOutOfRange {
                value: every,
                max: MAX_RESEED_EVERY,
            });
        }
        Ok(Self {
            secret,
            every: every as u32,
        })
    }

    /// The epoch length m, in waypoints.
    pub fn every(&self) -> u32 {
        self.every
    }

    /// The secret.
    pub fn secret(&self) -> &ChaosSecret {
        &self.secret
    }
}

/// The identity of a plan, which keyed epochs are bound to: SHA-256 of its
/// sampled contour, vicinity and map parameters (the encoding is in the
/// [module documentation](self)). Two plans that differ in any of these get
/// independent epochs from the same secret.
pub fn plan_identity(
    contour: &SampledContour,
    vicinity: &Vicinity,
    params: HenonParams,
) -> [u8; 32] {
    let mut hash = Sha256::new();
    hash.update(b"patrol/plan-identity/v1\0");
    hash.update((contour.len() as u64).to_be_bytes());
    for sample in contour.samples() {
        hash.update(sample.point.x.to_bits().to_be_bytes());
        hash.update(sample.point.y.to_bits().to_be_bytes());
    }
    let (tag, diameter) = match vicinity.adaptation() {
        Adaptation::None => (0u8, 0.0f64),
        Adaptation::Paper { diameter } => (1, diameter),
        Adaptation::Fit { diameter } => (2, diameter),
    };
    hash.update([tag]);
    hash.update(diameter.to_bits().to_be_bytes());
    hash.update([match vicinity.orientation() {
        Orientation::Fixed => 0u8,
        Orientation::Tangent => 1,
    }]);
    hash.update(params.a.to_bits().to_be_bytes());
    hash.update(params.b.to_bits().to_be_bytes());
    hash.finalize().into()
}

/// The epochs of one keyed plan: derives each epoch's starting state from
/// the plan key. Its `Debug` never shows the key.
#[derive(Clone)]
pub struct EpochSeeder {
    key: [u8; 32],
    every: u64,
}

impl std::fmt::Debug for EpochSeeder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("EpochSeeder")
            .field("key", &"redacted")
            .field("every", &self.every)
            .finish()
    }
}

impl EpochSeeder {
    /// The seeder of the plan whose identity is `identity`.
    pub fn new(reseeding: &Reseeding, identity: &[u8; 32]) -> Self {
        let mut mac = <Hmac<Sha256> as Mac>::new_from_slice(reseeding.secret.expose())
            .expect("HMAC takes a key of any length");
        mac.update(b"patrol/keyed/v1\0");
        mac.update(identity);
        mac.update(&reseeding.every.to_be_bytes());
        Self {
            key: mac.finalize().into_bytes().into(),
            every: u64::from(reseeding.every),
        }
    }

    /// The epoch length m, in waypoints.
    pub fn every(&self) -> u64 {
        self.every
    }

    /// The epoch's point of Ω before burn-in (steps 3 and 4 of the module
    /// documentation).
    pub fn candidate(&self, epoch: u64) -> HenonState {
        let mut record = [0u8; RECORD_BYTES];
        let mut stream = ChaCha20::new(&self.key.into(), &nonce(epoch).into());
        stream.seek(RECORD_BYTES as u64 * (epoch & RECORDS_PER_NONCE_MASK));
        stream.apply_keystream(&mut record);
        point_in_omega(&record)
    }

    /// `h_{jm}`, the state epoch `j` starts from: its candidate after
    /// [`BURN_IN_STEPS`] unemitted steps of the classical map.
    ///
    /// # Examples
    /// ```
    /// use patrol_core::keyed::{ChaosSecret, EpochSeeder, Reseeding};
    /// use patrol_core::trapping;
    /// let secret = ChaosSecret::from_hex("9f3c1a7e5b2d4c6f8a0e1b3d5f7a9c2e").unwrap();
    /// let seeder = EpochSeeder::new(&Reseeding::new(secret, 16).unwrap(), &[0; 32]);
    /// let (first, second) = (seeder.epoch_start(0), seeder.epoch_start(1));
    /// assert!(trapping::contains(first) && trapping::contains(second));
    /// assert_ne!(first, second);
    /// assert_eq!(first, seeder.epoch_start(0));
    /// ```
    pub fn epoch_start(&self, epoch: u64) -> HenonState {
        let mut h = self.candidate(epoch);
        for _ in 0..BURN_IN_STEPS {
            h = HenonParams::CLASSICAL.step(h);
        }
        h
    }

    /// The starts of the [`EPOCH_BATCH`] epochs from `batch · EPOCH_BATCH`
    /// on, the same bits as [`EpochSeeder::epoch_start`] of each: one
    /// keystream call for all, and their burn-ins run side by side, so that
    /// the independent chains of eq. (1) overlap in the processor.
    pub fn epoch_starts(&self, batch: u64) -> [HenonState; EPOCH_BATCH] {
        let first = batch * EPOCH_BATCH as u64;
        let mut records = [0u8; RECORD_BYTES * EPOCH_BATCH];
        // A batch is four whole blocks and 2³² is a multiple of 16, so one
        // nonce covers it.
        let mut stream = ChaCha20::new(&self.key.into(), &nonce(first).into());
        stream.seek(RECORD_BYTES as u64 * (first & RECORDS_PER_NONCE_MASK));
        stream.apply_keystream(&mut records);
        let mut xs = [0.0f64; EPOCH_BATCH];
        let mut ys = [0.0f64; EPOCH_BATCH];
        for (i, record) in records.chunks_exact(RECORD_BYTES).enumerate() {
            let h = point_in_omega(record);
            (xs[i], ys[i]) = (h.x, h.y);
        }
        let HenonParams { a, b } = HenonParams::CLASSICAL;
        for _ in 0..BURN_IN_STEPS {
            for i in 0..EPOCH_BATCH {
                // Eq. (1) in the contract's order, as `HenonParams::step`.
                let x = (ys[i] + 1.0) - (a * xs[i]) * xs[i];
                ys[i] = b * xs[i];
                xs[i] = x;
            }
        }
        std::array::from_fn(|i| HenonState::new(xs[i], ys[i]))
    }

    /// `h_n`, the state before waypoint `index`: `m − 1 + BURN_IN_STEPS`
    /// map steps at most, whatever the index.
    pub fn state_before(&self, index: u64) -> HenonState {
        let mut h = self.epoch_start(index / self.every);
        for _ in 0..index % self.every {
            h = HenonParams::CLASSICAL.step(h);
        }
        h
    }
}

/// Epochs whose starts [`EpochSeeder::epoch_starts`] derives at once.
pub const EPOCH_BATCH: usize = 16;

/// Keystream bytes per epoch.
const RECORD_BYTES: usize = 16;

/// Records under one nonce: 2³⁰ blocks of four, a quarter of the block
/// counter's range (the cipher refuses to run up to its very end).
const RECORDS_PER_NONCE_MASK: u64 = (1 << 32) - 1;

/// The nonce of epoch `epoch`'s record: `BE32(0) ‖ BE64(epoch >> 32)`.
fn nonce(epoch: u64) -> [u8; 12] {
    let mut nonce = [0u8; 12];
    nonce[4..].copy_from_slice(&(epoch >> 32).to_be_bytes());
    nonce
}

/// The bilinear image in Ω of the unit-square point a 16-byte record gives
/// (step 4 of the module documentation).
fn point_in_omega(record: &[u8]) -> HenonState {
    let unit = |word: &[u8]| {
        let word = u64::from_be_bytes(word.try_into().expect("an 8-byte slice"));
        (word >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    };
    let u = unit(&record[..8]);
    let v = unit(&record[8..16]);
    let [pa, pb, pc, pd] = trapping::OMEGA_VERTICES;
    let (wa, wb, wc, wd) = ((1.0 - u) * (1.0 - v), u * (1.0 - v), u * v, (1.0 - u) * v);
    HenonState::new(
        ((wa * pa.x + wb * pb.x) + wc * pc.x) + wd * pd.x,
        ((wa * pa.y + wb * pb.y) + wc * pc.y) + wd * pd.y,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    const SECRET: &str = "9f3c1a7e5b2d4c6f8a0e1b3d5f7a9c2e41d8b6a0c3e5f7092b4d6e8f1a3c5e70";

    fn seeder(every: u64) -> EpochSeeder {
        let secret = ChaosSecret::from_hex(SECRET).unwrap();
        EpochSeeder::new(&Reseeding::new(secret, every).unwrap(), &[7; 32])
    }

    #[test]
    fn secrets_must_be_long_random_hex() {
        assert!(ChaosSecret::from_hex(SECRET).is_ok());
        assert!(ChaosSecret::from_hex(&SECRET.to_uppercase()).is_ok());
        for bad in [
            "",
            "9f3c1a7e5b2d4c6f8a0e1b3d5f7a9c",      // 15 bytes
            "north-fence/night-north-fence/night", // a passphrase
            "9f3c1a7e5b2d4c6f8a0e1b3d5f7a9c2e1",   // odd
            &"0".repeat(64),                       // all zero
            &"deadbeef".repeat(8),                 // period 4
            &"00010001".repeat(8),                 // two distinct bytes
            &format!("{SECRET}{SECRET}{SECRET}"),  // 96 bytes
        ] {
            assert!(
                matches!(
                    ChaosSecret::from_hex(bad),
                    Err(ChaosError::InvalidSecret(_))
                ),
                "{bad}"
            );
        }
    }

    #[test]
    fn debug_never_shows_the_secret() {
        let secret = ChaosSecret::from_hex(SECRET).unwrap();
        let shown = format!(
            "{secret:?} {:?} {:?}",
            Reseeding::new(secret, 16),
            seeder(16)
        );
        assert!(!shown.to_lowercase().contains("9f3c"), "{shown}");
        assert!(!shown.contains("159"), "{shown}"); // 0x9f as decimal
    }

    #[test]
    fn reseed_every_is_bounded() {
        let secret = ChaosSecret::from_hex(SECRET).unwrap();
        assert!(Reseeding::new(secret, 0).is_err());
        assert!(Reseeding::new(secret, 4097).is_err());
        assert!(Reseeding::new(secret, 1).is_ok() && Reseeding::new(secret, 4096).is_ok());
    }

    #[test]
    fn epochs_start_in_omega_and_differ() {
        let s = seeder(16);
        let mut starts: Vec<_> = (0..2000)
            .map(|j| s.epoch_start(j))
            .inspect(|h| assert!(trapping::contains(*h)))
            .map(|h| (h.x.to_bits(), h.y.to_bits()))
            .collect();
        starts.sort_unstable();
        starts.dedup();
        assert_eq!(starts.len(), 2000);
    }

    #[test]
    fn high_epochs_use_the_nonce() {
        // j and j + 2³² share a block counter but not a nonce.
        let s = seeder(1);
        assert_ne!(s.candidate(5), s.candidate(5 + (1 << 32)));
        assert_ne!(s.candidate(4), s.candidate(5));
    }

    #[test]
    fn batches_give_the_single_epochs_bits() {
        let s = seeder(16);
        for batch in [0u64, 1, 7, (1 << 28) - 1, 1 << 28, (1 << 49) - 1] {
            let starts = s.epoch_starts(batch);
            for (i, h) in starts.iter().enumerate() {
                let single = s.epoch_start(batch * EPOCH_BATCH as u64 + i as u64);
                assert_eq!(
                    (h.x.to_bits(), h.y.to_bits()),
                    (single.x.to_bits(), single.y.to_bits())
                );
            }
        }
    }

    #[test]
    fn candidates_cover_omega_and_stay_inside() {
        assert_eq!(point_in_omega(&[0; 16]), trapping::OMEGA_VERTICES[0]);
        let s = seeder(16);
        let (mut min_x, mut max_x) = (f64::INFINITY, f64::NEG_INFINITY);
        for j in 0..20_000 {
            let c = s.candidate(j);
            assert!(trapping::contains(c), "{c:?}");
            min_x = min_x.min(c.x);
            max_x = max_x.max(c.x);
        }
        assert!(min_x < -1.0 && max_x > 1.0, "{min_x} {max_x}");
    }

    #[test]
    fn state_before_is_the_epoch_start_iterated() {
        let s = seeder(16);
        let mut h = s.epoch_start(3);
        for n in 48..64 {
            assert_eq!(s.state_before(n), h);
            h = HenonParams::CLASSICAL.step(h);
        }
        assert_ne!(s.state_before(64), h);
    }

    #[test]
    fn identity_depends_on_every_part() {
        use crate::contour::{Circle, Contour, Direction, Sampling};
        use nalgebra::Point2;
        let circle = |r| {
            Contour::Circle(
                Circle::new(Point2::new(0.0, 0.0), r, 0.0, Direction::CounterClockwise).unwrap(),
            )
            .sample(Sampling::Count(40))
            .unwrap()
        };
        let fit = Vicinity::new(Adaptation::Fit { diameter: 1.6 }, Orientation::Fixed).unwrap();
        let tangent =
            Vicinity::new(Adaptation::Fit { diameter: 1.6 }, Orientation::Tangent).unwrap();
        let base = plan_identity(&circle(5.0), &fit, HenonParams::CLASSICAL);
        assert_eq!(
            base,
            plan_identity(&circle(5.0), &fit, HenonParams::CLASSICAL)
        );
        assert_ne!(
            base,
            plan_identity(&circle(5.5), &fit, HenonParams::CLASSICAL)
        );
        assert_ne!(
            base,
            plan_identity(&circle(5.0), &tangent, HenonParams::CLASSICAL)
        );
        assert_ne!(
            base,
            plan_identity(&circle(5.0), &Vicinity::NONE, HenonParams::CLASSICAL)
        );
    }
}
