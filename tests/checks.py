"""The Python suites' check runner: each check is a named function; a failing one is printed
with its reason and the suite goes on, so one run reports every failure."""

import traceback

results: list[tuple[str, bool, str]] = []


def check(name: str, fn) -> None:
    try:
        fn()
        results.append((name, True, ""))
        print(f"PASS {name}", flush=True)
    except Exception as e:  # noqa: BLE001 - a failed check of any kind
        msg = f"{type(e).__name__}: {e}"
        results.append((name, False, msg))
        print(f"FAIL {name}: {msg}", flush=True)
        traceback.print_exc(limit=3)


def exit_code() -> int:
    """Prints the tally; 0 when every check passed."""
    passed = sum(1 for _, ok, _ in results if ok)
    failed = len(results) - passed
    print(f"{passed} passed, {failed} failed")
    return 0 if failed == 0 else 1
