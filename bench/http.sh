#!/usr/bin/env bash
# POST /v1/plans with 1,000 waypoints (circle, `fit`) under load from wrk in
# a second process, beside two baselines in the same server and the same run:
# POST /bench/naive (the same response planned once and serialised by
# serde_json on every request, as a minimal axum handler would) and POST
# /bench/precomputed (the same bytes computed once at start): requests/s, p50,
# p99 and their ratios. Then the NDJSON stream's throughput
# (POST /v1/plans/stream, endless, read by curl for a fixed number of lines),
# beside POST /bench/stream (the same lines, pre-formatted, through the same
# stream machinery).
# See BENCHMARKS.md.
#
#   [CONNECTIONS=16] [DURATION=10] [ROUNDS=3] [STREAM_WAYPOINTS=5000000] bench/http.sh
set -euo pipefail
cd "$(dirname "$0")/.."
source bench/lib.sh

connections=${CONNECTIONS:-16}
duration=${DURATION:-10}
rounds=${ROUNDS:-3}
stream_waypoints=${STREAM_WAYPOINTS:-5000000}

if ! command -v wrk >/dev/null; then
  echo "installing wrk (Debian package)"
  apt-get install -y wrk >/dev/null 2>&1 || { apt-get update >/dev/null && apt-get install -y wrk >/dev/null; }
fi
cargo build --release --bin patrol
trap stop_server EXIT
start_service "$bench_dir/http-server.log" \
  PATROL_BENCH_ROUTES=true \
  PATROL_CURSOR_KEYS=1:AAECAwQFBgcICQoLDA0ODxAREhMUFRYXGBkaGxwdHh8=
base="http://$HTTP_ADDR"
machine
echo "server PID $SERVER_PID on $HTTP_ADDR; $(wrk --version 2>&1 | head -1 | cut -d' ' -f1-2)"
echo "load average before: $(loadavg)"

# The request of src/http/bench.rs (PLAN_REQUEST); both routes must answer
# with the same bytes, or the comparison would be meaningless.
plan='{"contour":{"type":"circle","center":[0,0],"radius":5,"theta0":0},"samples":40,"vicinity":{"diameter":1.6,"adaptation":"fit","orientation":"fixed"},"chaos":{"a":1.4,"b":0.3,"seed":{"x":0.1,"y":0.1}}'
export BODY="$bench_dir/plan-1000.json"
printf '%s,"count":1000}' "$plan" >"$BODY"
for route in /v1/plans /bench/naive /bench/precomputed; do
  curl -sSf -H 'content-type: application/json' --data-binary @"$BODY" \
    -o "$bench_dir/answer-${route//\//_}.json" "$base$route"
done
for baseline in _bench_naive _bench_precomputed; do
  if ! cmp -s "$bench_dir/answer-_v1_plans.json" "$bench_dir/answer-$baseline.json"; then
    echo "POST /v1/plans and POST ${baseline//_//} answer differently" >&2
    exit 1
  fi
done
echo "request $(wc -c <"$BODY") bytes; the three routes answer the same $(wc -c <"$bench_dir/answer-_v1_plans.json") bytes"

# wrk's latency in milliseconds from a value such as 812.00us, 1.52ms or 1.01s.
to_ms() {
  awk '{ v = $1 + 0; if ($1 ~ /us$/) v /= 1000; else if ($1 ~ /ms$/) v += 0; else if ($1 ~ /s$/) v *= 1000; printf "%.3f", v }' <<<"$1"
}

# load ROUTE SECONDS: one wrk run; prints "requests/s p50_ms p99_ms".
load() {
  local out
  out=$(wrk -t1 -c"$connections" -d"$2"s --latency -s bench/post.lua "$base$1")
  if grep -q -e "Non-2xx" -e "Socket errors" <<<"$out"; then
    echo "$out" >&2
    echo "wrk saw errors on $1" >&2
    exit 1
  fi
  local rps p50 p99
  rps=$(awk '/^Requests\/sec:/ { print $2 }' <<<"$out")
  p50=$(to_ms "$(awk '$1 == "50%" { print $2 }' <<<"$out")")
  p99=$(to_ms "$(awk '$1 == "99%" { print $2 }' <<<"$out")")
  echo "$rps $p50 $p99"
}

median() {
  sort -g | awk '{ v[NR] = $1 } END { if (NR % 2) print v[(NR + 1) / 2]; else print (v[NR / 2] + v[NR / 2 + 1]) / 2 }'
}

echo "warming up: 2 s on each route"
load /v1/plans 2 >/dev/null
load /bench/naive 2 >/dev/null
load /bench/precomputed 2 >/dev/null

results="$bench_dir/http-results.txt"
: >"$results"
echo
echo "wrk -t1 -c$connections -d${duration}s --latency, $rounds rounds, the routes in turn"
echo
echo "| round | route | requests/s | p50 (ms) | p99 (ms) |"
echo "|---:|---|---:|---:|---:|"
for round in $(seq "$rounds"); do
  for route in /v1/plans /bench/naive /bench/precomputed; do
    measured=$(load "$route" "$duration")
    read -r rps p50 p99 <<<"$measured"
    echo "$route $rps $p50 $p99" >>"$results"
    echo "| $round | \`POST $route\` | $rps | $p50 | $p99 |"
  done
done
echo "load average after the load: $(loadavg)"

column() { awk -v r="$1" -v c="$2" '$1 == r { print $c }' "$results" | median; }
plan_rps=$(column /v1/plans 2)
plan_p50=$(column /v1/plans 3)
plan_p99=$(column /v1/plans 4)
naive_rps=$(column /bench/naive 2)
naive_p50=$(column /bench/naive 3)
naive_p99=$(column /bench/naive 4)
pre_rps=$(column /bench/precomputed 2)
pre_p50=$(column /bench/precomputed 3)
pre_p99=$(column /bench/precomputed 4)
echo
echo "Medians of the $rounds rounds:"
echo
echo "| | requests/s | p50 (ms) | p99 (ms) |"
echo "|---|---:|---:|---:|"
echo "| \`POST /v1/plans\` (1,000 waypoints) | $plan_rps | $plan_p50 | $plan_p99 |"
echo "| \`POST /bench/naive\` (the same response, serde_json each time) | $naive_rps | $naive_p50 | $naive_p99 |"
echo "| \`POST /bench/precomputed\` (the same bytes) | $pre_rps | $pre_p50 | $pre_p99 |"
ratio() {
  awk -v a="$plan_rps" -v b="$2" -v c="$plan_p50" -v d="$3" -v e="$plan_p99" -v f="$4" -v name="$1" \
    'BEGIN { printf "| plans against %s | %.2f | %.2f | %.2f |\n", name, a / b, d / c, f / e }'
}
ratio naive "$naive_rps" "$naive_p50" "$naive_p99"
ratio precomputed "$pre_rps" "$pre_p50" "$pre_p99"
echo
echo "(latency ratios are baseline / plans, so that 1 is parity and lower is worse for every column)"

# NDJSON: an endless stream read for a fixed number of lines, then the same
# lines pre-formatted (POST /bench/stream: the stream's own chunks, made
# once) through the same stream machinery; the rounds alternate.
ndjson_round() {
  local path=$1 started ended counted lines bytes rate
  started=$(date +%s%N)
  counted=$( { curl -sN -H 'content-type: application/json' --data-binary "$plan}" \
    "$base$path" || true; } | head -n "$stream_waypoints" | wc -lc)
  ended=$(date +%s%N)
  read -r lines bytes <<<"$counted"
  if [ "$lines" -ne "$stream_waypoints" ]; then
    echo "$path gave $lines lines, not $stream_waypoints" >&2
    exit 1
  fi
  rate=$(awk -v n="$lines" -v b="$bytes" -v t="$((ended - started))" \
    'BEGIN { printf "%.0f %.3f %.1f", n / (t / 1e9), t / 1e9, b / (t / 1e9) / 1e6 }')
  read -r wps seconds mbps <<<"$rate"
  echo "| $round | \`$path\` | $lines | $seconds | $wps | $mbps |"
}
# The baseline formats its lines on its first request; and they must be the
# stream's bytes.
cmp <(curl -sN -H 'content-type: application/json' --data-binary "$plan}" "$base/v1/plans/stream" \
  | head -n 100000) \
  <(curl -sN -H 'content-type: application/json' --data-binary "$plan}" "$base/bench/stream" \
  | head -n 100000)
echo
echo "NDJSON: POST /v1/plans/stream (endless) and POST /bench/stream, $stream_waypoints lines read by curl, $rounds rounds"
echo
echo "| round | route | waypoints | seconds | waypoints/s | MB/s |"
echo "|---:|---|---:|---:|---:|---:|"
rates=()
baseline_rates=()
for round in $(seq "$rounds"); do
  ndjson_round /v1/plans/stream
  rates+=("$wps")
  ndjson_round /bench/stream
  baseline_rates+=("$wps")
done
stream_median=$(printf '%s\n' "${rates[@]}" | median)
baseline_median=$(printf '%s\n' "${baseline_rates[@]}" | median)
echo
echo "median: $stream_median waypoints/s planned, $baseline_median pre-formatted; ratio $(awk -v a="$stream_median" -v b="$baseline_median" 'BEGIN { printf "%.2f", a / b }')"
echo "load average at the end: $(loadavg)"
stop_server
