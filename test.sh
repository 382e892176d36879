#!/usr/bin/env bash
# Runs every test of shellfrag: the Rust tests (physics, CLI, REST/WebSocket end-to-end), then
# each suite under tests/*/run.sh (browser, recordings, the quick reproduction, the 3-minute soak), which install
# what they need.
set -euo pipefail
cd "$(dirname "$0")"
target="${CARGO_TARGET_DIR:-$PWD/target}"
# Build the binary once and hand a copy to every suite, so none of them rebuilds it (a
# `cargo build` from inside a test would re-resolve features and recompile dependencies).
cargo build --release -p shellfrag
bin_dir="$(mktemp -d)"
trap 'rm -rf "$bin_dir"' EXIT
cp "$target/release/shellfrag" "$bin_dir/shellfrag"
export SHELLFRAG_BIN="$bin_dir/shellfrag"
cargo test --release --workspace
for suite in tests/*/run.sh; do
  [ -e "$suite" ] || continue
  echo "== $suite"
  bash "$suite"
done
