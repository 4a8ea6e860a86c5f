#!/usr/bin/env bash
# Goodput under overload: heavy requests (vicinity sweeps, simulations, and
# a mix of both with light plans) offered as a Poisson process at 0.5x to 4x
# the service's heavy capacity, 60 s a level, by bench/overload.py in a
# second process; goodput, p50 and p99 of the successes, shed rate, the
# server's peak RSS and the time until a normal request is back to its
# unloaded latency. Writes target/bench/overload.json and draws
# target/bench/overload.svg (bench/overload_plot.py). See BENCHMARKS.md.
#
#   [DURATION=60] [LEVELS=0.5,1,2,3,4] [WORKLOADS=sweep,simulation,mix] bench/overload.sh
set -euo pipefail
cd "$(dirname "$0")/.."
source bench/lib.sh

duration=${DURATION:-60}
levels=${LEVELS:-0.5,1,2,3,4}
workloads=${WORKLOADS:-sweep,simulation,mix}

cargo build --release --bin patrol
trap stop_server EXIT
start_service "$bench_dir/overload-server.log"
machine
workers=$(nproc)
echo "server PID $SERVER_PID on $HTTP_ADDR; $workers heavy workers (the default: one per core)"
echo "load average before: $(loadavg)"
python3 bench/overload.py --addr "$HTTP_ADDR" --pid "$SERVER_PID" --workers "$workers" \
  --duration "$duration" --levels "$levels" --workloads "$workloads" \
  --out "$bench_dir/overload.json"
python3 bench/overload_plot.py "$bench_dir/overload.json" "$bench_dir/overload.svg"
echo "figures: $bench_dir/overload.json; plot: $bench_dir/overload.svg"
