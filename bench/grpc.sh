#!/usr/bin/env bash
# StreamWaypoints throughput on one stream over loopback at batch sizes 1, 64
# and 1,024, beside a server streaming pre-built batches of the same size in
# the same process and run (the framework's ceiling). See BENCHMARKS.md.
#
#   bench/grpc.sh [--rounds N] [--sizes 1,64,1024] [--waypoints 2000000,10000000,10000000]
set -euo pipefail
cd "$(dirname "$0")/.."
source bench/lib.sh

cargo build --release -p patrol-bench --bin grpc_stream
machine
"$target_dir/release/grpc_stream" "$@"
