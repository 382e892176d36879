# Shared by the shell suites (tests/*/run.sh, which source it): `check NAME COMMAND...` runs
# one check and prints "ok   NAME" or "FAIL NAME", counting them in $pass and $fail;
# `find_binary` sets $BIN to $SHELLFRAG_BIN, or builds shellfrag (the checkout at $ROOT).
pass=0
fail=0
check() {
  local name="$1"
  shift
  if "$@"; then
    echo "ok   $name"
    pass=$((pass + 1))
  else
    echo "FAIL $name"
    fail=$((fail + 1))
  fi
}
find_binary() {
  if [ -n "${SHELLFRAG_BIN:-}" ]; then
    BIN="$SHELLFRAG_BIN"
  else
    (cd "$ROOT" && cargo build --release --bin shellfrag) || { echo "0 passed, 1 failed"; exit 1; }
    BIN="${CARGO_TARGET_DIR:-$ROOT/target}/release/shellfrag"
  fi
}
