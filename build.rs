//! Compiles `proto/patrol/v1/patrol.proto` with protox (a pure-Rust protobuf
//! compiler) so that no machine needs `protoc`, and keeps the descriptor set
//! for gRPC server reflection.

use std::path::PathBuf;

use prost::Message as _;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let protos = ["proto/patrol/v1/patrol.proto"];
    let descriptors = protox::compile(protos, ["proto"])?;
    let out_dir = PathBuf::from(std::env::var_os("OUT_DIR").ok_or("OUT_DIR is not set")?);
    std::fs::write(
        out_dir.join("patrol_descriptor.bin"),
        descriptors.encode_to_vec(),
    )?;
    // Prost's codec with buffers sized per call (src/grpc/codec.rs).
    tonic_prost_build::configure()
        .codec_path("crate::grpc::codec::SizedProstCodec")
        .build_client(true)
        .build_server(true)
        .compile_fds(descriptors)?;
    for proto in protos {
        println!("cargo:rerun-if-changed={proto}");
    }
    Ok(())
}
