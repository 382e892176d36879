#!/usr/bin/env bash
# The soak test (tests/src/bin/soak.rs): a mixed load on a real server on 127.0.0.1 with a
# kill -9 and a restart every R seconds, then the checks (checksums, no 5xx, RSS, descriptors
# and threads back at their baseline, the queue drained) and the figures.
#
#   run.sh [SECONDS [R]]   default 180 s with a restart every 60 s (the length CI runs, from
#                          ./test.sh); the tool's own defaults are 1800 s and 240 s
#                          (run.sh 1800 240)
#
# Bounded in time: the load stops after SECONDS, the end checks take at most about 3 minutes
# (queue drain 120 s, settle 30 s, the read-back), and `timeout` ends the tool 10 minutes past
# SECONDS whatever happens.
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
cd "$ROOT"
cargo build --release -p shellfrag-e2e --bin soak
seconds="${1:-180}"
timeout --kill-after=10 "$((seconds + 600))" \
  "${CARGO_TARGET_DIR:-$ROOT/target}/release/soak" --seconds "$seconds" --restart-every "${2:-60}"
