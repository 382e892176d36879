#!/usr/bin/env bash
# The soak test (tests/src/bin/soak.rs): a mixed load on a real server on 127.0.0.1 with a
# kill -9 and a restart every R seconds, then the checks (checksums, no 5xx, RSS, descriptors
# and threads back at their baseline, the queue drained) and the figures.
#
#   soak.sh [SECONDS [R]]  default 180 s with a restart every 60 s; the tool's own defaults
#                          are 1800 s and 240 s (soak.sh 1800 240)
#
# Not yet run by ./test.sh (which runs tests/*/run.sh): it fails one check, the server's
# threads (about 100 after the load against 7 idle) do not return to the baseline within 30 s:
# every recorded run leaves two Rerun SDK threads (RecordingStream, ChunkBatcher) alive.
# Renamed to run.sh once that is fixed, it joins CI as is.
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
cd "$ROOT"
cargo build --release -p shellfrag-e2e --bin soak
"${CARGO_TARGET_DIR:-$ROOT/target}/release/soak" --seconds "${1:-180}" --restart-every "${2:-60}"
