#!/usr/bin/env bash
# Memory of 10,000 concurrent idle Patrol sessions. The service runs as its
# own process; a client process opens the sessions over a few HTTP/2
# connections, each with a small window, leaves them idle after their first
# batch, and reads the server's VmRSS before and after. It does so ROUNDS
# times (default 4) on the same server, closing everything between rounds
# (is what a round freed reused by the next?), then once on a bare tonic
# server that holds the same calls idle (the framework's floor). See
# BENCHMARKS.md.
#
#   [ROUNDS=4] bench/sessions.sh [--sessions 10000] [--channels 10] [--window 16]
set -euo pipefail
cd "$(dirname "$0")/.."
source bench/lib.sh

cargo build --release -p patrol --bin patrol
cargo build --release -p patrol-bench --bin grpc_sessions
client="$target_dir/release/grpc_sessions"
# Ten connections need few descriptors; raise the limit in case more
# channels are asked for.
ulimit -n "$(ulimit -Hn)" 2>/dev/null || true
trap stop_server EXIT
machine
echo "open files limit $(ulimit -n); load average before: $(loadavg)"

# 1,000 sessions per connection fit under the default of 1,024 concurrent
# HTTP/2 streams per connection. A fixed key, so that no warning is logged.
start_service "$bench_dir/sessions-server.log" \
  PATROL_MAX_SESSIONS=20000 \
  PATROL_GRPC_MAX_CONCURRENT_STREAMS=1024 \
  PATROL_CURSOR_KEYS=1:AAECAwQFBgcICQoLDA0ODxAREhMUFRYXGBkaGxwdHh8=
for round in $(seq "${ROUNDS:-4}"); do
  echo
  echo "## the service (patrol serve, PID $SERVER_PID), round $round"
  "$client" client --addr "$GRPC_ADDR" --server-pid "$SERVER_PID" "$@"
done
stop_server

start_server "$bench_dir/sessions-baseline.log" grpc "$client" baseline
echo
echo "## the framework's floor (PID $SERVER_PID)"
"$client" client --addr "$GRPC_ADDR" --server-pid "$SERVER_PID" "$@"
stop_server
echo
echo "load average after: $(loadavg)"
