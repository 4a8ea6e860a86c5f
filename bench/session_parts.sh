#!/usr/bin/env bash
# What an idle Patrol session holds on the heap, part by part: the service
# runs under valgrind's DHAT while the client of bench/sessions.sh opens
# SESSIONS sessions and holds them idle; the heap at its peak (every session
# open) is then summed by part (bench/heap_parts.py), divided by the number
# of sessions. The same for the framework's floor (a bare tonic server
# holding the same calls), so that the two can be set side by side. Heap
# bytes only: the resident set (bench/sessions.sh) also counts what the
# allocator keeps around the blocks. See BENCHMARKS.md.
#
#   [SESSIONS=1000] [TOP=0] bench/session_parts.sh
set -euo pipefail
cd "$(dirname "$0")/.."
source bench/lib.sh

sessions=${SESSIONS:-1000}
top=${TOP:-0}
command -v valgrind >/dev/null || { echo "valgrind is needed (Debian package valgrind)" >&2; exit 1; }
cargo build --release -p patrol --bin patrol
cargo build --release -p patrol-bench --bin grpc_sessions
client="$target_dir/release/grpc_sessions"
machine

# profile NAME LISTENERS COMMAND...: COMMAND (which runs the server under
# DHAT, writing $bench_dir/dhat-NAME.json), the client against it, then the
# summary of its heap at the peak.
profile() {
  local name=$1 listeners=$2
  shift 2
  local out="$bench_dir/dhat-$name.json"
  rm -f "$out"
  # Under valgrind the server takes a while to bind.
  BIND_SECONDS=120 start_server "$bench_dir/dhat-$name.log" "$listeners" "$@"
  "$client" client --addr "$GRPC_ADDR" --server-pid "$SERVER_PID" \
    --sessions "$sessions" --channels 1 --settle-seconds 1 >"$bench_dir/dhat-$name-client.log"
  stop_server
  echo
  echo "## $name: heap at its peak with $sessions idle sessions"
  python3 bench/heap_parts.py "$out" --per "$sessions" --top "$top"
}

trap stop_server EXIT
# The same settings as bench/sessions.sh.
profile service http+grpc env PATROL_HTTP_ADDR=127.0.0.1:0 PATROL_GRPC_ADDR=127.0.0.1:0 \
  PATROL_MAX_SESSIONS=20000 PATROL_GRPC_MAX_CONCURRENT_STREAMS=1024 \
  PATROL_CURSOR_KEYS=1:AAECAwQFBgcICQoLDA0ODxAREhMUFRYXGBkaGxwdHh8= \
  valgrind --tool=dhat --dhat-out-file="$bench_dir/dhat-service.json" \
  "$target_dir/release/patrol" serve
profile floor grpc \
  valgrind --tool=dhat --dhat-out-file="$bench_dir/dhat-floor.json" "$client" baseline
