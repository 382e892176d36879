"""F(m) ~ m^-tau at each load of a sweep, fitted as docs/analysis.md fits the load nearest E_c:
all fragment masses but each run's largest, 5 log bins per decade of m/M_tot, F = count /
(bin width x realizations), a least-squares line of ln F on ln m over the bins with fragments
between m_lo = 2 M_tot/N and max(Mbar, 10 m_lo). No bootstrap (plain Python 3).

Usage: python3 tau.py SWEEP.csv [SWEEP.csv ...]  (each with SWEEP.masses.jsonl beside it)
"""
import csv
import json
import math
import sys
from collections import defaultdict


def read(paths):
    runs = defaultdict(list)  # load -> [(masses / M_tot, mbar / M_tot, n_nodes)]
    for path in paths:
        rows = {(float(r["load"]), int(r["seed"])): r for r in csv.DictReader(open(path))}
        for line in open(path[: -len(".csv")] + ".masses.jsonl"):
            m = json.loads(line)
            row = rows[(m["load"], m["seed"])]
            total = float(row["m_tot"])
            masses = sorted((x / total for x in m["masses"]), reverse=True)
            runs[m["load"]].append((masses, float(row["mbar_over_m_tot"]), m["n_nodes"]))
    return runs


def fit(runs, per_decade=5):
    n = runs[0][2]
    m_lo = 2.0 / n
    mbar = sum(r[1] for r in runs) / len(runs)
    m_hi = max(mbar, 10 * m_lo)
    counts = defaultdict(int)
    for masses, _, _ in runs:
        for x in masses[1:]:
            counts[math.floor(math.log10(x) * per_decade + 1e-9)] += 1
    points = []
    for k, c in counts.items():
        lo, hi = 10 ** (k / per_decade), 10 ** ((k + 1) / per_decade)
        centre = math.sqrt(lo * hi)
        if m_lo <= centre <= m_hi:
            points.append((math.log(centre), math.log(c / ((hi - lo) * len(runs)))))
    if len(points) < 3:
        return None
    mx = sum(p[0] for p in points) / len(points)
    my = sum(p[1] for p in points) / len(points)
    sxx = sum((p[0] - mx) ** 2 for p in points)
    sxy = sum((p[0] - mx) * (p[1] - my) for p in points)
    syy = sum((p[1] - my) ** 2 for p in points)
    slope = sxy / sxx
    r2 = sxy * sxy / (sxx * syy) if syy > 0 else 1.0
    xs = [p[0] for p in points]
    return -slope, r2, len(points), (max(xs) - min(xs)) / math.log(10)


if __name__ == "__main__":
    runs = read(sys.argv[1:])
    print("| load | runs | tau | R^2 | bins | decades |")
    print("|---|---|---|---|---|---|")
    for load in sorted(runs):
        f = fit(runs[load])
        if f is None:
            print(f"| {load} | {len(runs[load])} | (fewer than 3 bins) | | | |")
        else:
            print(f"| {load} | {len(runs[load])} | {f[0]:.3f} | {f[1]:.2f} | {f[2]} | {f[3]:.2f} |")
