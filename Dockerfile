# syntax=docker/dockerfile:1
#
# patrol: one static-ish binary (glibc only) in a distroless, non-root image.
#
#   docker build -t patrol:0.1.0 .
#   docker run --rm -p 8080:8080 -p 50051:50051 patrol:0.1.0
#
# The builder and the runtime are both Debian 12 (bookworm), so the binary's
# glibc matches the runtime's. The proto is compiled by protox inside build.rs:
# the image has no protoc, and PROTOC=/bin/false makes any build that would
# need one fail.

ARG RUST_VERSION=1.95.0

FROM rust:${RUST_VERSION}-slim-bookworm AS toolchain
ENV CARGO_TERM_COLOR=never \
    CARGO_INCREMENTAL=0 \
    PROTOC=/bin/false
WORKDIR /src

# The workspace's manifests with stub sources (see deploy/docker/cargo-skeleton.sh).
# This stage reruns on every change, but its output changes only when a
# manifest or Cargo.lock does, so the dependency layer below stays cached.
FROM toolchain AS skeleton
COPY . /context
RUN sh /context/deploy/docker/cargo-skeleton.sh /context /skeleton

FROM toolchain AS builder
# Dependencies only: cached until Cargo.toml, a crate manifest or Cargo.lock changes.
COPY --from=skeleton /skeleton/ ./
RUN cargo build --release --locked --bin patrol
# The real sources. Touch them so that cargo never mistakes one for the stub
# it replaces (COPY keeps the context's modification times).
COPY . .
RUN find . -path ./target -prune -o -name '*.rs' -exec touch {} + \
    && cargo build --release --locked --bin patrol \
    && install -D -m 0755 target/release/patrol /out/patrol

FROM gcr.io/distroless/cc-debian12:nonroot
LABEL org.opencontainers.image.title="patrol" \
      org.opencontainers.image.description="Chaotic boundary-patrol path planner: HTTP on 8080, gRPC on 50051" \
      org.opencontainers.image.licenses="Apache-2.0"
COPY --from=builder /out/patrol /usr/local/bin/patrol
# The service's defaults bind loopback; in a container it must listen on all
# interfaces. Every other setting keeps its default (see deploy/README.md).
ENV PATROL_HTTP_ADDR=0.0.0.0:8080 \
    PATROL_GRPC_ADDR=0.0.0.0:50051
# distroless "nonroot": uid and gid 65532, given numerically so that
# Kubernetes can verify runAsNonRoot.
USER 65532:65532
EXPOSE 8080/tcp 50051/tcp
ENTRYPOINT ["/usr/local/bin/patrol"]
CMD ["serve"]
