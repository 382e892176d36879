#!/usr/bin/env bash
# The reproduction suite: runs `shellfrag reproduce --preset quick` (both sweeps, the analysis,
# the report) and checks what it wrote. The command itself exits non-zero when one of the
# paper's qualitative facts does not hold (impact: Mbar has an interior maximum and M_max/M_tot
# falls continuously; pressure: M_max/M_tot jumps; F(m) is a power law over >= 1 decade), so a
# physics regression fails this suite. Prints "N passed, N failed"; exit status 1 on failure.
# SHELLFRAG_BIN=path skips the build.
set -uo pipefail
HERE="$(cd "$(dirname "$0")" && pwd)"
ROOT="$(cd "$HERE/../.." && pwd)"
# shellcheck source=../suite.sh
. "$HERE/../suite.sh"
find_binary
OUT="$(mktemp -d /tmp/shellfrag-reproduce.XXXXXX)"
start=$(date +%s)
check "reproduce --preset quick exits 0 (qualitative checks hold)" \
  "$BIN" reproduce --preset quick --out "$OUT"
secs=$(($(date +%s) - start))
echo "     (quick preset took ${secs} s)"
check "report.md has the results table" grep -q "| quantity | this run ± error | fit range / detail | paper |" "$OUT/report.md"
check "both sweeps were refined (report lists the added loads)" bash -c "grep -Eq '^\| impact_N2000 \| impact \| 2000 \| [^|]+ \| [0-9]' '$OUT/report.md' && grep -Eq '^\| pressure_N2000 \| pressure \| 2000 \| [^|]+ \| [0-9]' '$OUT/report.md'"
check "report.md has no failed check" bash -c "! grep -q '^- \[ \]' '$OUT/report.md'"
check "analysis.json lists both kinds" bash -c "grep -q '\"kind\": \"impact\"' '$OUT/analysis.json' && grep -q '\"kind\": \"pressure\"' '$OUT/analysis.json'"
for f in fig2_mass_distribution fig4_largest_fragment fig5_scaling_and_collapse; do
  check "figure $f.svg written" bash -c "head -c 200 '$OUT/figures/$f.svg' | grep -q '<svg'"
done
resumed() {
  local log
  log="$("$BIN" reproduce --preset quick --out "$OUT" 2>&1)" || return 1
  echo "$log" | grep -q 'sweep: 0 runs done' && ! echo "$log" | grep -q 'sweep: [1-9]'
}
check "sweeps resume: a second run does no new simulation" resumed
# The sharded part (the paper preset's N = 4 x 10^4 path): both shards of the quick preset's
# impact_N3000, each into its own file, then the report analyses them.
check "a shard runs only the sharded sweep, into its own file" bash -c "
  '$BIN' reproduce --preset quick --out '$OUT' --shard 0/2 >'$OUT/shard0.log' 2>&1 &&
  grep -q 'shard 0/2 of impact_N3000' '$OUT/shard0.log' &&
  [ \"\$(tail -n +2 '$OUT/sweeps/impact_N3000.shard-0-of-2.csv' | wc -l)\" -eq 3 ] &&
  [ ! -e '$OUT/sweeps/impact_N3000.shard-1-of-2.csv' ]"
check "the report counts a partial sharded sweep (3 of 6 runs)" bash -c "
  '$BIN' reproduce --preset quick --out '$OUT' >/dev/null 2>&1 &&
  grep -Eq '^\| impact_N3000 \| impact \| 3000 \| 1.2,1.6,2.2 \| 2 \| 3 of 6 \| [0-9]+ \| 1 \|' '$OUT/report.md'"
check "with both shards the report analyses N = 3000 (6 of 6 runs)" bash -c "
  '$BIN' reproduce --preset quick --out '$OUT' --shard 1/2 >/dev/null 2>&1 &&
  '$BIN' reproduce --preset quick --out '$OUT' --no-check >/dev/null 2>&1 &&
  grep -Eq '^\| impact_N3000 \| impact \| 3000 \| 1.2,1.6,2.2 \| 2 \| 6 of 6 \| [0-9]+ \| 2 \|' '$OUT/report.md' &&
  grep -q '^| impact N = 3000 | 6 | 2 |' '$OUT/report.md'"
check "--shard names the field and the allowed form on bad input" bash -c "
  ! '$BIN' reproduce --preset quick --out '$OUT' --shard 2/2 2>'$OUT/err' && grep -q 'shard' '$OUT/err' && grep -q '0 <= i < n' '$OUT/err'"
check "analyze --check re-analyses the merged sweeps" \
  "$BIN" analyze --input "$OUT/sweeps/impact_N2000.csv" "$OUT/sweeps/pressure_N2000.csv" --out "$OUT/re" --bootstrap 20 --check --quiet
echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ] && rm -rf "$OUT"
[ "$fail" -eq 0 ]
