//! # patrol
//!
//! The service around [`patrol_core`]: plans chaotic patrol paths over HTTP
//! and gRPC, with the same JSON on the command line.
//!
//! Data flows one way: wire request ([`wire`]) → validated spec
//! ([`domain`], "parse, don't validate") → `patrol-core` → representation
//! ([`render`]). Handlers ([`http`]) are thin; no numerics live here.

pub mod auth;
pub mod chaos_secrets;
pub mod cli;
pub mod config;
pub mod cursor;
pub mod domain;
pub mod error;
pub mod geo;
pub mod grpc;
pub mod http;
pub mod metrics;
pub mod paper;
pub mod render;
pub mod service;
pub mod session;
pub mod startup;
pub mod telemetry;
pub mod tls;
pub mod wire;

pub use config::Config;
pub use error::ServiceError;
pub use startup::Application;
