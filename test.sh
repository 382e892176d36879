#!/usr/bin/env bash
# Runs every test of shellfrag: the Rust tests (physics, CLI, REST/WebSocket end-to-end), then
# each suite under tests/*/run.sh (browser, recordings), which install what they need.
set -euo pipefail
cd "$(dirname "$0")"
cargo test --release --workspace
for suite in tests/*/run.sh; do
  [ -e "$suite" ] || continue
  echo "== $suite"
  bash "$suite"
done
