//! The service's configuration: one typed struct, layered
//! defaults → optional TOML or JSON file → `PATROL_*` environment → flags.
//!
//! Every setting is declared once, in the `settings!` macro, which derives the
//! full [`Config`], the partial [`ConfigLayer`] that a file, the environment
//! or the command line supplies, and the table of [`SETTINGS`] the README
//! documents. The environment is passed in as a map, so tests never touch the
//! process environment.

use std::collections::BTreeMap;
use std::fmt;
use std::net::SocketAddr;
use std::path::Path;
use std::str::FromStr;
use std::time::Duration;

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Prefix of every environment variable the service reads.
pub const ENV_PREFIX: &str = "PATROL_";

/// The environment variable naming a configuration file; it is not a setting.
pub const CONFIG_FILE_ENV: &str = "PATROL_CONFIG";

/// How log lines are written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LogFormat {
    /// Human-readable lines. The default.
    #[default]
    Text,
    /// One JSON object per line, for log collectors.
    Json,
}

impl FromStr for LogFormat {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "text" => Ok(Self::Text),
            "json" => Ok(Self::Json),
            other => Err(format!("expected `text` or `json`, got `{other}`")),
        }
    }
}

impl fmt::Display for LogFormat {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Text => "text",
            Self::Json => "json",
        })
    }
}

/// Whether TLS clients must present a certificate that `tls_client_ca` signed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ClientAuth {
    /// Every connection presents one; the handshake fails without it. The
    /// default.
    #[default]
    Required,
    /// Connections without one are accepted, but reach only the routes that
    /// `auth_exempt_health` exempts (probes cannot present a certificate);
    /// everything else answers 403 (HTTP) or UNAUTHENTICATED (gRPC). A
    /// certificate that is presented must verify, or the handshake fails.
    Optional,
}

impl FromStr for ClientAuth {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "required" => Ok(Self::Required),
            "optional" => Ok(Self::Optional),
            other => Err(format!("expected `required` or `optional`, got `{other}`")),
        }
    }
}

impl fmt::Display for ClientAuth {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Required => "required",
            Self::Optional => "optional",
        })
    }
}

/// Why the configuration could not be loaded.
#[derive(Debug, Error)]
pub enum ConfigError {
    /// The configuration file could not be read.
    #[error("cannot read configuration file {path}: {source}")]
    Read {
        /// The file.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The configuration file is not valid TOML or JSON for [`ConfigLayer`].
    #[error("configuration file {path}: {detail}")]
    File {
        /// The file.
        path: String,
        /// What is wrong.
        detail: String,
    },
    /// An environment variable does not parse.
    #[error("environment variable {name}={value:?}: {detail}")]
    Env {
        /// The variable.
        name: String,
        /// Its value.
        value: String,
        /// What is wrong.
        detail: String,
    },
    /// A `PATROL_*` variable names no setting (most likely a typo).
    #[error("environment variable {name} is not a setting; known: {known}")]
    UnknownEnv {
        /// The variable.
        name: String,
        /// The known variables.
        known: String,
    },
    /// A setting is out of range.
    #[error("setting {name} = {value} is not allowed: {allowed}")]
    Invalid {
        /// The setting.
        name: &'static str,
        /// Its value.
        value: String,
        /// What is allowed.
        allowed: String,
    },
    /// A setting is unset although another one needs it.
    #[error("setting {name} must be set when {needed_by} is")]
    Missing {
        /// The unset setting.
        name: &'static str,
        /// The setting that needs it.
        needed_by: &'static str,
    },
    /// A file a setting names cannot be used.
    #[error("setting {name} = {path}: {detail}")]
    Unusable {
        /// The setting.
        name: &'static str,
        /// The file.
        path: String,
        /// What is wrong with it.
        detail: String,
    },
    /// Several of the above, all found in one pass.
    #[error("{} configuration errors:\n{}", .0.len(), .0.iter().map(|e| format!("  - {e}")).collect::<Vec<_>>().join("\n"))]
    Several(Vec<ConfigError>),
}

impl ConfigError {
    /// One error for `errors`: `Ok` when there is none, else
    /// [`ConfigError::from_many`].
    ///
    /// # Errors
    /// As described.
    pub fn from_all(errors: Vec<ConfigError>) -> Result<(), ConfigError> {
        if errors.is_empty() {
            Ok(())
        } else {
            Err(Self::from_many(errors))
        }
    }

    /// The error itself when `errors` holds one, [`ConfigError::Several`]
    /// when it holds more.
    pub fn from_many(mut errors: Vec<ConfigError>) -> ConfigError {
        if errors.len() == 1 {
            errors.remove(0)
        } else {
            ConfigError::Several(errors)
        }
    }
}

/// One documented setting: its name, environment variable, default and
/// meaning.
#[derive(Debug, Clone, Copy)]
pub struct Setting {
    /// Field name, also the key in a configuration file.
    pub name: &'static str,
    /// The flag of `patrol serve`.
    pub flag: &'static str,
    /// The environment variable.
    pub env: &'static str,
    /// The default, as text.
    pub default: &'static str,
    /// What it does (the doc comment, with its leading space).
    pub doc: &'static str,
}

/// A secret setting: kept out of `Debug` output and serialisation, so it
/// never reaches a log line.
#[derive(Clone, Default, PartialEq, Eq, Deserialize)]
#[serde(transparent)]
pub struct Secret(String);

impl Secret {
    /// The secret text.
    pub fn expose(&self) -> &str {
        &self.0
    }
}

impl std::fmt::Debug for Secret {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(if self.0.is_empty() {
            "(unset)"
        } else {
            "(secret)"
        })
    }
}

impl Serialize for Secret {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(if self.0.is_empty() { "" } else { "(secret)" })
    }
}

impl std::str::FromStr for Secret {
    type Err = std::convert::Infallible;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Ok(Self(s.to_owned()))
    }
}

macro_rules! settings {
    ($( $(#[doc = $doc:literal])+ $name:ident : $ty:ty = $default:expr, $default_text:literal, $flag:literal, $env:literal; )*) => {
        /// The service's configuration. See the module documentation for
        /// how it is layered, and [`SETTINGS`] for every field.
        #[derive(Debug, Clone, PartialEq, Serialize)]
        pub struct Config {
            $( $(#[doc = $doc])+ pub $name: $ty, )*
        }

        impl Default for Config {
            fn default() -> Self {
                Self { $( $name: $default, )* }
            }
        }

        /// A partial configuration: what one layer (a file, the environment,
        /// the command line) sets. Unset fields leave the layer below.
        #[derive(Debug, Clone, Default, PartialEq, Deserialize, clap::Args)]
        #[serde(deny_unknown_fields)]
        pub struct ConfigLayer {
            $( $(#[doc = $doc])+ #[arg(long = $flag)] pub $name: Option<$ty>, )*
        }

        impl ConfigLayer {
            /// The settings found in `env` (`PATROL_*` variables).
            ///
            /// # Errors
            /// [`ConfigError::Env`] for a value that does not parse,
            /// [`ConfigError::UnknownEnv`] for a `PATROL_*` variable that is
            /// no setting.
            pub fn from_env(env: &BTreeMap<String, String>) -> Result<Self, ConfigError> {
                let mut layer = Self::default();
                for (name, value) in env {
                    if !name.starts_with(ENV_PREFIX) || name == CONFIG_FILE_ENV {
                        continue;
                    }
                    match name.as_str() {
                        $( $env => {
                            layer.$name = Some(value.parse::<$ty>().map_err(|e| ConfigError::Env {
                                name: name.clone(),
                                value: value.clone(),
                                detail: e.to_string(),
                            })?);
                        } )*
                        _ => {
                            return Err(ConfigError::UnknownEnv {
                                name: name.clone(),
                                known: [$( $env ),*].join(", "),
                            })
                        }
                    }
                }
                Ok(layer)
            }
        }

        impl Config {
            /// Overrides every field `layer` sets.
            pub fn apply(&mut self, layer: ConfigLayer) {
                $( if let Some(value) = layer.$name { self.$name = value; } )*
            }
        }

        /// Every setting, for documentation.
        pub const SETTINGS: &[Setting] = &[
            $( Setting {
                name: stringify!($name),
                flag: concat!("--", $flag),
                env: $env,
                default: $default_text,
                doc: concat!($($doc),+),
            }, )*
        ];
    };
}

settings! {
    /// Address the HTTP server listens on.
    http_addr: SocketAddr = SocketAddr::from(([127, 0, 0, 1], 8080)), "127.0.0.1:8080", "http-addr", "PATROL_HTTP_ADDR";
    /// Address the gRPC server listens on.
    grpc_addr: SocketAddr = SocketAddr::from(([127, 0, 0, 1], 50051)), "127.0.0.1:50051", "grpc-addr", "PATROL_GRPC_ADDR";
    /// Whether the gRPC server offers server reflection (`grpc.reflection.v1`, and `v1alpha` for older tools).
    grpc_reflection: bool = true, "true", "grpc-reflection", "PATROL_GRPC_REFLECTION";
    /// Largest gRPC message accepted or sent, in bytes.
    grpc_max_message_bytes: usize = 4 * 1024 * 1024, "4194304", "grpc-max-message-bytes", "PATROL_GRPC_MAX_MESSAGE_BYTES";
    /// Most concurrent HTTP/2 streams (calls) per gRPC connection.
    grpc_max_concurrent_streams: u32 = 1024, "1024", "grpc-max-concurrent-streams", "PATROL_GRPC_MAX_CONCURRENT_STREAMS";
    /// Most gRPC requests served at once on one connection; further ones wait.
    grpc_concurrency_per_connection: usize = 1024, "1024", "grpc-concurrency-per-connection", "PATROL_GRPC_CONCURRENCY_PER_CONNECTION";
    /// Interval of HTTP/2 keepalive pings on gRPC connections, in milliseconds.
    grpc_keepalive_interval_ms: u64 = 30_000, "30000", "grpc-keepalive-interval-ms", "PATROL_GRPC_KEEPALIVE_INTERVAL_MS";
    /// Time to wait for a keepalive ping's answer before closing the connection, in milliseconds.
    grpc_keepalive_timeout_ms: u64 = 10_000, "10000", "grpc-keepalive-timeout-ms", "PATROL_GRPC_KEEPALIVE_TIMEOUT_MS";
    /// Most patrol sessions (bidirectional `Patrol` calls) open at once; beyond it new ones get RESOURCE_EXHAUSTED.
    max_sessions: usize = 20_000, "20000", "max-sessions", "PATROL_MAX_SESSIONS";
    /// Cursor keys, comma-separated `ID:KEY` with KEY 32 bytes in base64; the largest ID seals, all open. Empty: a random key per process (cursors then survive neither a restart nor another replica).
    cursor_keys: Secret = Secret::default(), "", "cursor-keys", "PATROL_CURSOR_KEYS";
    /// API keys, comma-separated; requests must carry one as `Authorization: Bearer KEY` (HTTP) or `authorization` metadata (gRPC). Empty, with no `api_keys_file`: no authentication.
    api_keys: Secret = Secret::default(), "", "api-keys", "PATROL_API_KEYS";
    /// A file of API keys, one a line (`#` starts a comment line), added to `api_keys`.
    api_keys_file: String = String::new(), "", "api-keys-file", "PATROL_API_KEYS_FILE";
    /// Whether `/healthz`, `/readyz`, `/metrics` and `grpc.health.v1` answer without an API key.
    auth_exempt_health: bool = true, "true", "auth-exempt-health", "PATROL_AUTH_EXEMPT_HEALTH";
    /// TLS certificate chain (PEM file, server certificate first) for both listeners; with `tls_key`. Empty: plain text.
    tls_cert: String = String::new(), "", "tls-cert", "PATROL_TLS_CERT";
    /// Private key (PEM file: PKCS#8, PKCS#1 or SEC1) of `tls_cert`.
    tls_key: String = String::new(), "", "tls-key", "PATROL_TLS_KEY";
    /// CA certificates (PEM file) that client certificates must chain to; when set, clients are verified (mTLS) on both listeners, as `tls_client_auth` says. Needs `tls_cert`.
    tls_client_ca: String = String::new(), "", "tls-client-ca", "PATROL_TLS_CLIENT_CA";
    /// With `tls_client_ca`: `required` (the handshake fails without a client certificate) or `optional` (without one, only the routes `auth_exempt_health` exempts answer; others get 403 or UNAUTHENTICATED).
    tls_client_auth: ClientAuth = ClientAuth::Required, "required", "tls-client-auth", "PATROL_TLS_CLIENT_AUTH";
    /// Most TLS handshakes in progress at once, both listeners together; beyond it new connections are closed at once (and counted as failed handshakes), so a flood of connections that never finish their handshake holds bounded memory.
    tls_max_handshakes: usize = 1024, "1024", "tls-max-handshakes", "PATROL_TLS_MAX_HANDSHAKES";
    /// Named chaos secrets for keyed plans (`chaos.seed.secret_ref`), comma-separated `NAME:HEX` with HEX 32 to 128 hex digits (`openssl rand -hex 32`). Empty: requests can only send their secret inline.
    chaos_secrets: Secret = Secret::default(), "", "chaos-secrets", "PATROL_CHAOS_SECRETS";
    /// A file of named chaos secrets, one `NAME:HEX` a line (`#` starts a comment line), added to `chaos_secrets`.
    chaos_secrets_file: String = String::new(), "", "chaos-secrets-file", "PATROL_CHAOS_SECRETS_FILE";
    /// Lifetime of sealed cursors, in seconds; 0 means they never expire.
    cursor_ttl_seconds: u64 = 0, "0", "cursor-ttl-seconds", "PATROL_CURSOR_TTL_SECONDS";
    /// Log filter, in `tracing` env-filter syntax (`info`, `patrol=debug,tower_http=info`).
    log_level: String = "info".to_owned(), "info", "log-level", "PATROL_LOG_LEVEL";
    /// Log line format: `text` or `json`.
    log_format: LogFormat = LogFormat::Text, "text", "log-format", "PATROL_LOG_FORMAT";
    /// Largest accepted request body, in bytes (larger: 413).
    body_limit: usize = 1024 * 1024, "1048576", "body-limit", "PATROL_BODY_LIMIT";
    /// Most waypoints in one finite plan, and most points in one bifurcation diagram.
    max_count: u64 = 100_000, "100000", "max-count", "PATROL_MAX_COUNT";
    /// Most contour samples per lap.
    max_samples: u64 = 100_000, "100000", "max-samples", "PATROL_MAX_SAMPLES";
    /// Most polygon vertices or spline points.
    max_points: usize = 10_000, "10000", "max-points", "PATROL_MAX_POINTS";
    /// Most map iterations one request may cost (analyses, and seeking to a `start_index`).
    max_iterations: u64 = 10_000_000, "10000000", "max-iterations", "PATROL_MAX_ITERATIONS";
    /// Most robot states sampled in one simulation response (streams are not capped).
    max_samples_out: u64 = 100_000, "100000", "max-samples-out", "PATROL_MAX_SAMPLES_OUT";
    /// Most RK4 steps one robot simulation, stream, surveillance analysis or vicinity sweep may cost.
    max_steps: u64 = 10_000_000, "10000000", "max-steps", "PATROL_MAX_STEPS";
    /// Most work one predictability analysis may cost, in units of one map step with its waypoint (10 to 20 ns), as bounded from its grid before it runs; the default grid's bound is about 5.4e8 (its actual work about 3.5e7).
    max_attack_cost: u64 = 1_000_000_000, "1000000000", "max-attack-cost", "PATROL_MAX_ATTACK_COST";
    /// Time limit for a client to send a request's headers, in milliseconds; slower connections are closed. With TLS, the handshake has the same limit, on both listeners.
    header_timeout_ms: u64 = 10_000, "10000", "header-timeout-ms", "PATROL_HEADER_TIMEOUT_MS";
    /// Time limit for producing a response's head, in milliseconds (streams run on after it); a gRPC client's shorter `grpc-timeout` applies instead. Work past it stops.
    request_timeout_ms: u64 = 30_000, "30000", "request-timeout-ms", "PATROL_REQUEST_TIMEOUT_MS";
    /// Time limit for a client to send a request's body once its headers are in, in milliseconds; slower requests get 408. A request takes its `concurrency_limit` slot only once its body is in.
    body_timeout_ms: u64 = 10_000, "10000", "body-timeout-ms", "PATROL_BODY_TIMEOUT_MS";
    /// Time limit for a client to take more of a response, in milliseconds: an HTTP connection on which nothing could be written for that long is closed, and a stream whose client has taken no chunk (or gRPC message) for that long ends, freeing its `max_streams` slot.
    write_timeout_ms: u64 = 30_000, "30000", "write-timeout-ms", "PATROL_WRITE_TIMEOUT_MS";
    /// Most requests served at once, HTTP and gRPC together (a request holds its slot until its work has stopped); beyond it requests are shed with 503 or RESOURCE_EXHAUSTED.
    concurrency_limit: usize = 64, "64", "concurrency-limit", "PATROL_CONCURRENCY_LIMIT";
    /// Heavy requests (simulations, sweeps, surveillance runs, analyses, plans of 10,000 waypoints or more) computed at once, HTTP and gRPC together; 0 means one per CPU core. Each runs on one core at its unloaded speed.
    heavy_workers: usize = 0, "0", "heavy-workers", "PATROL_HEAVY_WORKERS";
    /// Heavy requests waiting for a worker; 0 means as many as `heavy_workers`, so that an admitted request waits at most about one run. Beyond it, or when the work ahead and a request's own estimated time would pass its deadline, a heavy request is refused at once with 503 or RESOURCE_EXHAUSTED.
    heavy_queue: usize = 0, "0", "heavy-queue", "PATROL_HEAVY_QUEUE";
    /// Most streams (of waypoints or of robot states) open at once; beyond it new streams are shed with 503.
    max_streams: usize = 64, "64", "max-streams", "PATROL_MAX_STREAMS";
    /// Most streams open at once from one client address, HTTP and gRPC together; beyond it new streams get 429 or RESOURCE_EXHAUSTED. Behind a proxy or NAT, its clients share one address.
    max_streams_per_client: usize = 16, "16", "max-streams-per-client", "PATROL_MAX_STREAMS_PER_CLIENT";
    /// Most HTTP connections open at once from one client address; a connection beyond it is answered 429 and closed (beyond twice it, closed unanswered). Behind a proxy or NAT, its clients share one address.
    max_connections_per_client: usize = 256, "256", "max-connections-per-client", "PATROL_MAX_CONNECTIONS_PER_CLIENT";
    /// Messages a producer thread may have ready ahead of a slow client, per stream: chunks of 64 robot states or VDA 5050 order updates, or gRPC batches above 512 waypoints (64 for a plan placed on the Earth); a plan's NDJSON waypoints and smaller gRPC batches are made as the transport asks for them, without a producer. A producer that finds the buffer full waits until its client has taken half of it.
    stream_buffer: usize = 16, "16", "stream-buffer", "PATROL_STREAM_BUFFER";
    /// On shutdown, time spent reporting not-ready while still serving, in milliseconds, so load balancers stop routing here first.
    drain_delay_ms: u64 = 0, "0", "drain-delay-ms", "PATROL_DRAIN_DELAY_MS";
    /// Whether to serve the console, a web page at `/` and `/console/` that calls the `/v1` API (with the API key its user types in); the page itself answers without an API key and holds no secret.
    console: bool = true, "true", "console", "PATROL_CONSOLE";
    /// Whether to serve `POST /bench/precomputed` and `POST /bench/naive`, the baselines of the HTTP benchmark (a plan response computed once at start, sent as bytes or serialised by serde_json on every request); for benchmarks only, never documented in the API.
    bench_routes: bool = false, "false", "bench-routes", "PATROL_BENCH_ROUTES";
}

impl Config {
    /// Loads the layers in order: defaults, then `file` (TOML, or JSON when
    /// its name ends in `.json`), then `env`, then `flags`; and validates the
    /// result.
    ///
    /// # Errors
    /// Any [`ConfigError`].
    pub fn load(
        file: Option<&Path>,
        env: &BTreeMap<String, String>,
        flags: ConfigLayer,
    ) -> Result<Self, ConfigError> {
        let mut config = Self::default();
        if let Some(path) = file {
            config.apply(ConfigLayer::from_file(path)?);
        }
        config.apply(ConfigLayer::from_env(env)?);
        config.apply(flags);
        config.validate()?;
        Ok(config)
    }

    /// Checks every setting's range: the settings alone, without the files
    /// they name (which [`crate::service::Settings::parse`] reads, once, into
    /// the runtime types).
    ///
    /// # Errors
    /// [`ConfigError::Invalid`] naming the setting out of range, or
    /// [`ConfigError::Several`] naming every one.
    pub fn validate(&self) -> Result<(), ConfigError> {
        use patrol_core::contour::{MAX_POINTS, MAX_SAMPLES, MIN_SAMPLES};
        let mut errors = Vec::new();
        let mut check = |name: &'static str, ok: bool, value: String, allowed: String| {
            if !ok {
                errors.push(ConfigError::Invalid {
                    name,
                    value,
                    allowed,
                });
            }
        };
        check(
            "body_limit",
            self.body_limit >= 1024,
            self.body_limit.to_string(),
            "at least 1024 bytes".into(),
        );
        check(
            "max_count",
            (1..=patrol_core::analysis::containment::MAX_WAYPOINTS).contains(&self.max_count),
            self.max_count.to_string(),
            format!("1 to {}", patrol_core::analysis::containment::MAX_WAYPOINTS),
        );
        check(
            "max_samples",
            (MIN_SAMPLES..=MAX_SAMPLES).contains(&self.max_samples),
            self.max_samples.to_string(),
            format!("{MIN_SAMPLES} to {MAX_SAMPLES}"),
        );
        check(
            "max_points",
            (3..=MAX_POINTS).contains(&self.max_points),
            self.max_points.to_string(),
            format!("3 to {MAX_POINTS}"),
        );
        check(
            "max_iterations",
            (1..=patrol_core::analysis::lyapunov::MAX_ITERATIONS).contains(&self.max_iterations),
            self.max_iterations.to_string(),
            format!("1 to {}", patrol_core::analysis::lyapunov::MAX_ITERATIONS),
        );
        check(
            "max_samples_out",
            self.max_samples_out >= 2,
            self.max_samples_out.to_string(),
            "at least 2".into(),
        );
        check(
            "max_attack_cost",
            self.max_attack_cost >= 1,
            self.max_attack_cost.to_string(),
            "at least 1".into(),
        );
        check(
            "max_steps",
            (1..=patrol_core::robot::MAX_STEPS).contains(&self.max_steps),
            self.max_steps.to_string(),
            format!("1 to {}", patrol_core::robot::MAX_STEPS),
        );
        for (name, value) in [
            ("header_timeout_ms", self.header_timeout_ms),
            ("request_timeout_ms", self.request_timeout_ms),
            ("body_timeout_ms", self.body_timeout_ms),
            ("write_timeout_ms", self.write_timeout_ms),
        ] {
            check(name, value >= 1, value.to_string(), "at least 1".into());
        }
        for (name, value) in [
            ("concurrency_limit", self.concurrency_limit),
            ("max_streams", self.max_streams),
            ("max_streams_per_client", self.max_streams_per_client),
            (
                "max_connections_per_client",
                self.max_connections_per_client,
            ),
            ("stream_buffer", self.stream_buffer),
            ("max_sessions", self.max_sessions),
            ("tls_max_handshakes", self.tls_max_handshakes),
            (
                "grpc_concurrency_per_connection",
                self.grpc_concurrency_per_connection,
            ),
            (
                "grpc_max_concurrent_streams",
                self.grpc_max_concurrent_streams as usize,
            ),
        ] {
            check(name, value >= 1, value.to_string(), "at least 1".into());
        }
        check(
            "grpc_max_message_bytes",
            self.grpc_max_message_bytes >= 1024,
            self.grpc_max_message_bytes.to_string(),
            "at least 1024 bytes".into(),
        );
        for (name, value) in [
            (
                "grpc_keepalive_interval_ms",
                self.grpc_keepalive_interval_ms,
            ),
            ("grpc_keepalive_timeout_ms", self.grpc_keepalive_timeout_ms),
        ] {
            check(name, value >= 1, value.to_string(), "at least 1".into());
        }
        check(
            "log_level",
            tracing_subscriber::EnvFilter::try_new(&self.log_level).is_ok(),
            self.log_level.clone(),
            "a tracing env-filter directive such as `info` or `patrol=debug`".into(),
        );
        ConfigError::from_all(errors)
    }

    /// The cursor key ring from [`Config::cursor_keys`] and
    /// [`Config::cursor_ttl_seconds`]; `Ok(None)` when no key is configured.
    ///
    /// # Errors
    /// A malformed key list.
    pub fn cursor_key_ring(
        &self,
    ) -> Result<Option<crate::cursor::KeyRing>, crate::cursor::KeyRingError> {
        let entries: Vec<String> = self
            .cursor_keys
            .expose()
            .split(',')
            .map(str::trim)
            .filter(|e| !e.is_empty())
            .map(str::to_owned)
            .collect();
        if entries.is_empty() {
            return Ok(None);
        }
        crate::cursor::KeyRing::parse(&entries, self.cursor_ttl()).map(Some)
    }

    /// [`Config::cursor_ttl_seconds`], `None` for no expiry.
    pub fn cursor_ttl(&self) -> Option<u64> {
        (self.cursor_ttl_seconds > 0).then_some(self.cursor_ttl_seconds)
    }

    /// Heavy requests computed at once: [`Config::heavy_workers`], or one
    /// per CPU core when it is 0.
    pub fn heavy_workers(&self) -> usize {
        match self.heavy_workers {
            0 => std::thread::available_parallelism().map_or(1, usize::from),
            n => n,
        }
    }

    /// Heavy requests waiting for a worker at most:
    /// [`Config::heavy_queue`], or [`Config::heavy_workers`] when it is 0.
    pub fn heavy_queue(&self) -> usize {
        match self.heavy_queue {
            0 => self.heavy_workers(),
            n => n,
        }
    }

    /// [`Config::request_timeout_ms`] as a duration.
    pub fn request_timeout(&self) -> Duration {
        Duration::from_millis(self.request_timeout_ms)
    }

    /// [`Config::header_timeout_ms`] as a duration.
    pub fn header_timeout(&self) -> Duration {
        Duration::from_millis(self.header_timeout_ms)
    }

    /// [`Config::body_timeout_ms`] as a duration.
    pub fn body_timeout(&self) -> Duration {
        Duration::from_millis(self.body_timeout_ms)
    }

    /// [`Config::write_timeout_ms`] as a duration.
    pub fn write_timeout(&self) -> Duration {
        Duration::from_millis(self.write_timeout_ms)
    }

    /// [`Config::drain_delay_ms`] as a duration.
    pub fn drain_delay(&self) -> Duration {
        Duration::from_millis(self.drain_delay_ms)
    }
}

impl ConfigLayer {
    /// The settings in a TOML file, or a JSON file when the name ends in
    /// `.json`.
    ///
    /// # Errors
    /// [`ConfigError::Read`] or [`ConfigError::File`].
    pub fn from_file(path: &Path) -> Result<Self, ConfigError> {
        let shown = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Read {
            path: shown.clone(),
            source,
        })?;
        let is_json = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("json"));
        if is_json {
            serde_json::from_str(&text).map_err(|e| ConfigError::File {
                path: shown,
                detail: e.to_string(),
            })
        } else {
            toml::from_str(&text).map_err(|e| ConfigError::File {
                path: shown,
                detail: e.to_string(),
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env(pairs: &[(&str, &str)]) -> BTreeMap<String, String> {
        pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect()
    }

    #[test]
    fn defaults_are_the_documented_ones() {
        let c = Config::load(None, &BTreeMap::new(), ConfigLayer::default()).unwrap();
        assert_eq!(c.http_addr.to_string(), "127.0.0.1:8080");
        assert_eq!(c.grpc_addr.to_string(), "127.0.0.1:50051");
        assert_eq!(c, Config::default());
        for s in SETTINGS {
            assert!(s.env.starts_with(ENV_PREFIX), "{}", s.env);
            assert_eq!(s.env, format!("PATROL_{}", s.name.to_uppercase()));
            assert_eq!(s.flag, format!("--{}", s.name.replace('_', "-")));
        }
    }

    /// Every documented default (the README's table is made of them) is the
    /// real one: each, given as its environment variable, changes nothing.
    #[test]
    fn every_documented_default_is_the_real_one() {
        for s in SETTINGS {
            let layer = ConfigLayer::from_env(&env(&[(s.env, s.default)]))
                .unwrap_or_else(|e| panic!("{}'s documented default does not parse: {e}", s.name));
            let mut c = Config::default();
            c.apply(layer);
            assert_eq!(
                c,
                Config::default(),
                "{} is documented as {:?}, which is not its default",
                s.name,
                s.default
            );
        }
    }

    #[test]
    fn layers_apply_in_order_file_env_flags() {
        let dir = std::env::temp_dir().join(format!("patrol-config-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("patrol.toml");
        std::fs::write(
            &file,
            "http_addr = \"0.0.0.0:9000\"\nmax_count = 7\nlog_format = \"json\"\n",
        )
        .unwrap();
        let env = env(&[
            ("PATROL_MAX_COUNT", "8"),
            ("PATROL_BODY_LIMIT", "4096"),
            ("PATROL_CONFIG", "ignored-here"),
            ("HOME", "/root"),
        ]);
        let flags = ConfigLayer {
            body_limit: Some(8192),
            ..ConfigLayer::default()
        };
        let c = Config::load(Some(&file), &env, flags).unwrap();
        assert_eq!(c.http_addr.to_string(), "0.0.0.0:9000"); // file
        assert_eq!(c.log_format, LogFormat::Json); // file
        assert_eq!(c.max_count, 8); // env over file
        assert_eq!(c.body_limit, 8192); // flag over env
        assert_eq!(c.max_samples, Config::default().max_samples); // default

        let json = dir.join("patrol.json");
        std::fs::write(&json, r#"{"max_streams": 3}"#).unwrap();
        let c = Config::load(Some(&json), &BTreeMap::new(), ConfigLayer::default()).unwrap();
        assert_eq!(c.max_streams, 3);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn bad_environment_is_named() {
        let err = ConfigLayer::from_env(&env(&[("PATROL_MAX_COUNT", "many")])).unwrap_err();
        assert!(
            matches!(err, ConfigError::Env { ref name, .. } if name == "PATROL_MAX_COUNT"),
            "{err}"
        );
        let err = ConfigLayer::from_env(&env(&[("PATROL_MAX_CONUT", "1")])).unwrap_err();
        assert!(matches!(err, ConfigError::UnknownEnv { .. }), "{err}");
        let err = ConfigLayer::from_env(&env(&[("PATROL_LOG_FORMAT", "xml")])).unwrap_err();
        assert!(
            err.to_string().contains("expected `text` or `json`"),
            "{err}"
        );
    }

    #[test]
    fn out_of_range_settings_are_refused() {
        let flags = ConfigLayer {
            max_samples: Some(10_000_000),
            ..ConfigLayer::default()
        };
        let err = Config::load(None, &BTreeMap::new(), flags).unwrap_err();
        assert!(
            matches!(
                err,
                ConfigError::Invalid {
                    name: "max_samples",
                    ..
                }
            ),
            "{err}"
        );
        let flags = ConfigLayer {
            stream_buffer: Some(0),
            ..ConfigLayer::default()
        };
        assert!(Config::load(None, &BTreeMap::new(), flags).is_err());
    }

    #[test]
    fn slow_client_limits_must_be_positive() {
        let flags = ConfigLayer {
            body_timeout_ms: Some(0),
            write_timeout_ms: Some(0),
            max_streams_per_client: Some(0),
            max_connections_per_client: Some(0),
            ..ConfigLayer::default()
        };
        let err = Config::load(None, &BTreeMap::new(), flags).unwrap_err();
        let ConfigError::Several(all) = &err else {
            panic!("four errors expected, got {err}");
        };
        let names: Vec<&str> = all
            .iter()
            .map(|e| match e {
                ConfigError::Invalid { name, .. } => *name,
                other => panic!("unexpected {other}"),
            })
            .collect();
        assert_eq!(
            names,
            [
                "body_timeout_ms",
                "write_timeout_ms",
                "max_streams_per_client",
                "max_connections_per_client"
            ]
        );
    }

    /// The README's configuration table lists every setting as declared.
    #[test]
    fn readme_documents_every_setting() {
        let readme = include_str!("../README.md");
        for s in SETTINGS {
            let row = format!(
                "| `{}` | `{}` | `{}` | `{}` | {} |",
                s.name,
                s.env,
                s.flag,
                s.default,
                s.doc.trim()
            );
            assert!(readme.contains(&row), "README lacks the row\n{row}");
        }
    }

    #[test]
    fn unknown_file_keys_are_refused() {
        let dir = std::env::temp_dir().join(format!("patrol-config-bad-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("patrol.toml");
        std::fs::write(&file, "http_adr = \"0.0.0.0:9000\"\n").unwrap();
        let err = ConfigLayer::from_file(&file).unwrap_err();
        assert!(err.to_string().contains("http_adr"), "{err}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
