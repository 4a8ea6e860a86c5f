#!/usr/bin/env bash
# Wall time of a detection-probability estimate over 256 secrets for the
# paper's polygon (Figs. 8-9: p = 100, d = 1.6): eight robots of a keyed
# fleet spread L/8 apart, two laps each, sensors of 0.8 m, the trials and
# the sweep on one worker of the service (and on a second one it lends while
# no other request waits). The release build serves on free
# loopback ports; each request's wall time is curl's, REPEAT times (default
# 3). See BENCHMARKS.md.
#
#   [REPEAT=3] [TRIALS=256] [ROBOTS=8] bench/detection.sh
set -euo pipefail
cd "$(dirname "$0")/.."
source bench/lib.sh

cargo build --release --bin patrol
trap stop_server EXIT
machine
echo "load average before: $(loadavg)"
# 257 runs of eight robots take about 1.7e7 RK4 steps, more than the
# default max_steps of one request (1e7), and may take longer than the
# default 30 s deadline on a slow machine.
start_service "$bench_dir/detection-server.log" PATROL_MAX_STEPS=100000000 \
  PATROL_REQUEST_TIMEOUT_MS=300000

trials="${TRIALS:-256}"
robots="${ROBOTS:-8}"
ids=$(seq -s, -f '{"id": "robot-%g"}' 1 "$robots")
body=$(cat <<JSON
{
  "contour": {"type": "polygon", "vertices": [[-4, -4], [-2, 4], [4, 4], [2, 2], [4, 0]]},
  "samples": 100,
  "vicinity": {"diameter": 1.6},
  "chaos": {"seed": {"secret": "5a1e2f9c7b3d8e4a6c0f1b2d3e4f5a6b7c8d9e0f1a2b3c4d5e6f708192a3b4c5"}, "reseed_every": 16},
  "robots": [$ids],
  "end": {"laps": 2},
  "surveillance": {"sensor_range": 0.8},
  "tau": 20,
  "trials": $trials
}
JSON
)
echo "detection estimate: $robots robots, $trials trials and the sweep, 2 laps each"
for i in $(seq "${REPEAT:-3}"); do
  out="$bench_dir/detection-$i.json"
  time_total=$(curl -s -o "$out" -w '%{time_total}' \
    -H 'content-type: application/json' -d "$body" "http://$HTTP_ADDR/v1/fleet/analysis/detection")
  python3 - "$out" "$time_total" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
c = r["chaotic"]
print(f"  {float(sys.argv[2]):.2f} s wall: weakest point {c['weakest']['probability']:.3f} "
      f"[{c['weakest']['interval'][0]:.3f}, {c['weakest']['interval'][1]:.3f}], "
      f"mean {c['mean_probability']:.3f}; sweep worst idleness {r['sweep']['worst_idleness']:.2f} s, "
      f"chaotic mean worst idleness {c['mean_worst_idleness']:.2f} s")
PY
done
steps=$(curl -s "http://$HTTP_ADDR/metrics" | sed -n 's/^patrol_simulation_steps_total \([0-9.e+]*\)$/\1/p')
echo "RK4 steps simulated in all: $steps"
