//! Types and service stubs generated from `proto/patrol/v1/patrol.proto`.

#![allow(missing_docs, clippy::all, clippy::pedantic)]

tonic::include_proto!("patrol.v1");

/// The encoded file descriptor set, for server reflection.
pub const FILE_DESCRIPTOR_SET: &[u8] =
    include_bytes!(concat!(env!("OUT_DIR"), "/patrol_descriptor.bin"));
