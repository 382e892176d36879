#!/usr/bin/env bash
# The browser test of the viewer: installs Chromium (Debian) and the npm packages if missing,
# builds and starts the real server on a free loopback port with a temporary data directory,
# runs tests/browser/viewer.test.mjs, replay.test.mjs, events.test.mjs and plate.test.mjs with
# node's test runner, and stops the server. Screenshots go to tests/artifacts/.
#
# `run.sh perf [nodes] [seconds]` instead measures the page's cost per frame and its frame rate
# during the break-up (tests/browser/frame_cost.mjs, default 10^5 nodes; on demand, not in CI).
set -euo pipefail
HERE="$(cd "$(dirname "$0")" && pwd)"
ROOT="$(cd "$HERE/../.." && pwd)"

if [ ! -x /usr/bin/chromium ]; then
  echo "== installing chromium (Debian package)"
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null
fi

npm_install() {
  if [ -f "$1/package-lock.json" ]; then
    (cd "$1" && npm ci --no-audit --no-fund --loglevel=error)
  else
    (cd "$1" && npm install --no-audit --no-fund --loglevel=error)
  fi
}
[ -d "$ROOT/web/node_modules/three" ] && [ -d "$ROOT/web/node_modules/uplot" ] || npm_install "$ROOT/web"
[ -d "$HERE/node_modules/playwright-core" ] && [ -d "$HERE/node_modules/pngjs" ] || npm_install "$HERE"

if [ -n "${SHELLFRAG_BIN:-}" ]; then
  BIN="$SHELLFRAG_BIN"
else
  (cd "$ROOT" && cargo build --release --bin shellfrag)
  BIN="${CARGO_TARGET_DIR:-$ROOT/target}/release/shellfrag"
fi

PORT="$(node -e "const s=require('net').createServer();s.listen(0,'127.0.0.1',()=>{console.log(s.address().port);s.close()})")"
DATA="$(mktemp -d /tmp/shellfrag-browser-data.XXXXXX)"
LOG="$DATA/server.log"
"$BIN" serve --addr "127.0.0.1:$PORT" --data-dir "$DATA" --web-dir "$ROOT/web" --no-npm-install >"$LOG" 2>&1 &
SERVER_PID=$!
cleanup() {
  kill "$SERVER_PID" 2>/dev/null || true
  wait "$SERVER_PID" 2>/dev/null || true
  rm -rf "$DATA"
}
trap cleanup EXIT

URL="http://127.0.0.1:$PORT"
for _ in $(seq 1 100); do
  if node -e "fetch('$URL/api/health').then(r=>process.exit(r.ok?0:1),()=>process.exit(1))"; then break; fi
  if ! kill -0 "$SERVER_PID" 2>/dev/null; then echo "server exited:"; cat "$LOG"; exit 1; fi
  sleep 0.2
done

cd "$HERE"
if [ "${1:-}" = perf ]; then
  node frame_cost.mjs "$URL" "${2:-100000}" "${3:-10}"
  exit
fi
status=0
SHELLFRAG_URL="$URL" node --test --test-concurrency=1 --test-reporter=spec viewer.test.mjs replay.test.mjs events.test.mjs plate.test.mjs || status=$?
if [ "$status" -ne 0 ]; then echo "== server log"; tail -n 50 "$LOG"; fi
exit "$status"
