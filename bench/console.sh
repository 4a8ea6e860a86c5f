#!/usr/bin/env bash
# The console in headless Chromium (Debian's chromium and chromium-driver,
# driven by WebDriver against the service on a loopback port): first paint,
# the time from an input's change to a drawn plan of 1,000 waypoints, and the
# frame rate while a 10-minute simulation plays over 100,000 waypoints.
# The measurement is the ignored test `console_benchmark` in
# tests/console.rs. See BENCHMARKS.md.
#
#   bench/console.sh
set -euo pipefail
cd "$(dirname "$0")/.."
if ! command -v chromium >/dev/null || ! command -v chromedriver >/dev/null; then
  echo "installing chromium and chromium-driver (Debian packages)"
  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium chromium-driver >/dev/null
fi
chromium --version
cargo nextest run --release --test console --run-ignored only --no-capture console_benchmark 2>&1 \
  | grep -E '^(load|plan of|playing)'
