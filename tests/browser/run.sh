#!/usr/bin/env bash
# The browser test of the viewer: installs Chromium (Debian) and the npm packages if missing,
# builds and starts the real server on a free loopback port with a temporary data directory
# (and a second one that needs a token), runs tests/browser/viewer.test.mjs, replay.test.mjs,
# events.test.mjs, plate.test.mjs, video.test.mjs, access.test.mjs and study.test.mjs (the open
# server imports a CLI sweep file) with node's test runner, and stops the servers. Screenshots go
# to tests/artifacts/. ffmpeg (Debian package) reads the videos back; it is installed if missing.
#
# `run.sh perf [nodes] [seconds]` instead measures the page's cost per frame and its frame rate
# during the break-up (tests/browser/frame_cost.mjs, default 10^5 nodes; on demand, not in CI).
# `run.sh video [nodes]` times the video of the README's run (tests/browser/video_time.mjs).
set -euo pipefail
HERE="$(cd "$(dirname "$0")" && pwd)"
ROOT="$(cd "$HERE/../.." && pwd)"

if [ ! -x /usr/bin/chromium ]; then
  echo "== installing chromium (Debian package)"
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null
fi

if ! command -v ffprobe >/dev/null; then
  echo "== installing ffmpeg (Debian package)"
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends ffmpeg >/dev/null
fi

npm_install() {
  if [ -f "$1/package-lock.json" ]; then
    (cd "$1" && npm ci --no-audit --no-fund --loglevel=error)
  else
    (cd "$1" && npm install --no-audit --no-fund --loglevel=error)
  fi
}
[ -d "$ROOT/web/node_modules/three" ] && [ -d "$ROOT/web/node_modules/uplot" ] && [ -d "$ROOT/web/node_modules/mediabunny" ] || npm_install "$ROOT/web"
[ -d "$HERE/node_modules/playwright-core" ] && [ -d "$HERE/node_modules/pngjs" ] || npm_install "$HERE"

if [ -n "${SHELLFRAG_BIN:-}" ]; then
  BIN="$SHELLFRAG_BIN"
else
  (cd "$ROOT" && cargo build --release --bin shellfrag)
  BIN="${CARGO_TARGET_DIR:-$ROOT/target}/release/shellfrag"
fi

free_port() { node -e "const s=require('net').createServer();s.listen(0,'127.0.0.1',()=>{console.log(s.address().port);s.close()})"; }
DATA="$(mktemp -d /tmp/shellfrag-browser-data.XXXXXX)"
PIDS=()
cleanup() {
  for pid in "${PIDS[@]}"; do kill "$pid" 2>/dev/null || true; wait "$pid" 2>/dev/null || true; done
  rm -rf "$DATA"
}
trap cleanup EXIT

# start_server NAME [ARGS...]: a server on a free port with its own data directory and log
# ($DATA/NAME.log); sets URL once its health answers (any HTTP status: 401 with --token).
start_server() {
  local name="$1"; shift
  local port; port="$(free_port)"
  "$BIN" serve --addr "127.0.0.1:$port" --data-dir "$DATA/$name" --web-dir "$ROOT/web" --no-npm-install "$@" >"$DATA/$name.log" 2>&1 &
  local pid=$!
  PIDS+=("$pid")
  URL="http://127.0.0.1:$port"
  for _ in $(seq 1 100); do
    if node -e "fetch('$URL/api/health').then(()=>process.exit(0),()=>process.exit(1))"; then return; fi
    if ! kill -0 "$pid" 2>/dev/null; then echo "server $name exited:"; cat "$DATA/$name.log"; exit 1; fi
    sleep 0.2
  done
}

# A CLI sweep file the open server imports (study.test.mjs: its points have rows, not runs).
"$BIN" sweep --kind impact --loads 0.6,1.5 --realizations 2 --config "$ROOT/configs/springs.json" \
  --set nodes=300 --set max_time=4 --out "$DATA/import/cli.csv" --quiet
start_server open --import "$DATA/import"
cd "$HERE"
if [ "${1:-}" = perf ]; then
  node frame_cost.mjs "$URL" "${2:-100000}" "${3:-10}"
  exit
fi
if [ "${1:-}" = video ]; then
  node video_time.mjs "$URL" "${2:-10000}"
  exit
fi
OPEN_URL="$URL"
# A second server that needs a token, for the page's token prompt (access.test.mjs).
TOKEN_VALUE="$(node -e "console.log(require('crypto').randomBytes(24).toString('hex'))")"
printf '%s\n' "$TOKEN_VALUE" >"$DATA/token"
start_server guarded --token "$DATA/token"
status=0
SHELLFRAG_URL="$OPEN_URL" SHELLFRAG_TOKEN_URL="$URL" SHELLFRAG_TOKEN_VALUE="$TOKEN_VALUE" \
  node --test --test-concurrency=1 --test-reporter=spec viewer.test.mjs replay.test.mjs events.test.mjs plate.test.mjs video.test.mjs access.test.mjs study.test.mjs || status=$?
if [ "$status" -ne 0 ]; then
  for log in "$DATA"/*.log; do echo "== server log $log"; tail -n 50 "$log"; done
fi
exit "$status"
