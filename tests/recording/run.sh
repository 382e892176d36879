#!/usr/bin/env bash
# Recording tests: `shellfrag run --rrd`, then the official Rerun client (rerun-sdk from PyPI, the
# same version as the `rerun` crate) verifies the file and a Python test reads it back.
#
# Environment: SHELLFRAG_BIN (binary to test; default: build it), SHELLFRAG_VENV (virtual
# environment; default ~/.cache/shellfrag-venv), RERUN_VERSION (default: the crate's version).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
version="${RERUN_VERSION:-$(sed -n 's/^rerun = { version = "=\([0-9.]*\)".*/\1/p' "$root/Cargo.toml")}"
venv="${SHELLFRAG_VENV:-$HOME/.cache/shellfrag-venv}"
export RERUN_ANALYTICS=off

if [ -z "${SHELLFRAG_BIN:-}" ]; then
  (cd "$root" && cargo build --release -p shellfrag --quiet)
  SHELLFRAG_BIN="${CARGO_TARGET_DIR:-$root/target}/release/shellfrag"
fi
[ -x "$SHELLFRAG_BIN" ] || { echo "no shellfrag binary at $SHELLFRAG_BIN"; exit 1; }

if ! "$venv/bin/python" -c "import rerun, sys; sys.exit(rerun.__version__ != '$version')" 2>/dev/null; then
  echo "installing rerun-sdk==$version into $venv"
  python3 -m venv "$venv"
  "$venv/bin/pip" install --quiet --disable-pip-version-check "rerun-sdk==$version"
fi

work="$(mktemp -d "${TMPDIR:-/tmp}/shellfrag-recording.XXXXXX")"
trap 'rm -rf "$work"' EXIT
SHELLFRAG_BIN="$SHELLFRAG_BIN" RERUN="$venv/bin/rerun" WORK="$work" \
  "$venv/bin/python" "$here/test_recording.py"
