//! The gRPC transport (`patrol.v1.PatrolPlanner`).

pub mod pb;
