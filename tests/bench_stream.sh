#!/usr/bin/env bash
# Stream overhead benchmark: wall time of a 10^5-node run with 10 clients at 30 fps versus no
# client (see tests/tests/bench_stream.rs for the knobs: BENCH_NODES, BENCH_MAX_TIME, ...).
set -euo pipefail
cd "$(dirname "$0")/.."
exec cargo test --release -p shellfrag-e2e --test bench_stream -- --ignored --nocapture "$@"
