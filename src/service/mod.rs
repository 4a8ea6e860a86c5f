//! The transport-neutral layer under HTTP, gRPC and the command line.
//!
//! - [`settings`]: the configuration, parsed once into the runtime types,
//!   every error reported at start-up.
//! - [`state`]: what every transport shares, and the service's phase in its
//!   life (serving, draining, closing).
//! - [`admission`]: the request permits (one concurrency limit for both
//!   transports, refused at once when spent), deadlines and stop signals,
//!   and the stream and session permits.
//! - [`budget`]: heavy work admitted by cost, one request per worker, with
//!   a short queue and refusal of what could not meet its deadline.
//! - [`exec`]: light work inline, heavy work on the blocking pool, stopped
//!   when its caller goes away or its deadline passes.
//! - The use cases, each from its wire request to the core's result, shared
//!   by HTTP, gRPC and the command line: [`plans`], [`fleets`], [`simulations`],
//!   [`analyses`] and [`sessions`] (a robot's session over a stream).
//! - [`stream`]: one engine under every stream, yielding batches and why
//!   the stream ended.
//!
//! The transports translate their requests into wire types and specs
//! ([`crate::wire`], [`crate::domain`]), admit them here, run them here, and
//! render the results ([`crate::render`]); nothing here knows HTTP or gRPC.

pub mod admission;
pub mod analyses;
pub mod budget;
pub mod contours;
pub mod cost;
pub mod exec;
pub mod fleets;
pub mod plans;
pub mod sessions;
pub mod settings;
pub mod simulations;
pub mod state;
pub mod stream;

pub use admission::{Admission, Call};
pub use settings::Settings;
pub use state::{AppState, Phase};
