//! The patrol service: HTTP and gRPC transports over `patrol-core`.

pub mod cursor;
pub mod grpc;
pub mod session;
