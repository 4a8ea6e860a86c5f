# Shared by the benchmark scripts; sourced, not run.

target_dir="${CARGO_TARGET_DIR:-$PWD/target}"
bench_dir="$target_dir/bench"
mkdir -p "$bench_dir"

machine() {
  echo "machine: $(nproc) CPUs, $(sed -n 's/^model name[[:space:]]*: //p' /proc/cpuinfo | head -1), $(uname -sr), $(rustc --version)"
}

loadavg() {
  cut -d' ' -f1-3 /proc/loadavg
}

# start_server LOG LISTENERS COMMAND [ARG...] runs COMMAND in the background
# with its standard error in LOG, waits until it has logged
# "serving gRPC ... local_addr=ADDR" (and "serving HTTP ..." when LISTENERS
# is `http+grpc`), and sets SERVER_PID, GRPC_ADDR and HTTP_ADDR; it waits
# BIND_SECONDS (default 10).
start_server() {
  local log=$1 listeners=$2
  shift 2
  # The log exists before the first read below, however late the server
  # starts writing it.
  : >"$log"
  "$@" 2>"$log" &
  SERVER_PID=$!
  local bind_seconds=${BIND_SECONDS:-10}
  for _ in $(seq $((bind_seconds * 20))); do
    HTTP_ADDR=$(sed -n 's/.*serving HTTP.*local_addr=\([0-9.:]*\).*/\1/p' "$log")
    GRPC_ADDR=$(sed -n 's/.*serving gRPC.*local_addr=\([0-9.:]*\).*/\1/p' "$log")
    if [ -n "$GRPC_ADDR" ] && { [ "$listeners" = grpc ] || [ -n "$HTTP_ADDR" ]; }; then
      return 0
    fi
    if ! kill -0 "$SERVER_PID" 2>/dev/null; then
      echo "the server exited; its log:" >&2
      cat "$log" >&2
      return 1
    fi
    sleep 0.05
  done
  echo "the server did not bind within $bind_seconds s; its log is $log" >&2
  return 1
}

# start_service LOG [NAME=VALUE ...] starts `patrol serve` from the release
# build on free loopback ports (port 0), with the given environment.
start_service() {
  local log=$1
  shift
  start_server "$log" http+grpc \
    env PATROL_HTTP_ADDR=127.0.0.1:0 PATROL_GRPC_ADDR=127.0.0.1:0 "$@" \
    "$target_dir/release/patrol" serve
}

# stop_server stops the server started last, by its PID, and waits for it.
stop_server() {
  if [ -n "${SERVER_PID:-}" ] && kill -0 "$SERVER_PID" 2>/dev/null; then
    kill -TERM "$SERVER_PID"
    wait "$SERVER_PID" || true
  fi
  SERVER_PID=
}
