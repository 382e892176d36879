"""docs/figures/pressure_leak.svg: M_max/M_tot against P0/P* and F(m) at the load nearest P_c,
for the sealed gas against leaking ones (docs/reproduction.md, "A gas that leaks").

    python3 docs/figures/src/pressure_leak.py OUT.svg SEALED.csv LEAK1.csv LEAK10.csv

The CSVs are `shellfrag sweep` outputs (pressure, N = 10^4), each with its `.masses.jsonl`
beside it (the same name with `.masses.jsonl` for `.csv`). Needs matplotlib.
"""
import csv, json, collections, math, sys
import matplotlib
matplotlib.use("svg")
import matplotlib.pyplot as plt
plt.rcParams["svg.hashsalt"] = "shellfrag"
plt.rcParams["svg.fonttype"] = "none"
out, sealed, leak1, leak10 = sys.argv[1:5]
# (label, sweep file, colour, the load of its F(m): nearest its P_c)
sets = [("sealed (u = 0, the paper's)", sealed, "#444444", 0.1833333333333),
        ("leak u = 1", leak1, "#1f77b4", 0.1833333333333),
        ("leak u = 10", leak10, "#d62728", 0.2)]
fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4.2))
for label, path, col, fm_load in sets:
    rows = list(csv.DictReader(open(path)))
    g = collections.defaultdict(list)
    for r in rows:
        g[float(r["load"])].append(float(r["m_max_over_m_tot"]))
    xs = sorted(g)
    a.plot(xs, [sum(g[x]) / len(g[x]) for x in xs], "-o", color=col, ms=4, label=label)
    for x in xs:
        a.plot([x] * len(g[x]), g[x], ".", color=col, alpha=0.35, ms=5)
    # F(m) at fm_load: fragments per realization per unit mass, 5 log bins per decade, in node masses
    runs = [json.loads(l) for l in open(path[: -len(".csv")] + ".masses.jsonl")]
    runs = [r for r in runs if abs(r["load"] - fm_load) < 1e-9]
    m_node = sum(runs[0]["masses"]) / runs[0]["n_nodes"]
    edges = [10 ** (k / 5) for k in range(0, 22)]
    counts = [0] * (len(edges) - 1)
    for r in runs:
        for m in r["masses"]:
            s = m / m_node
            for k in range(len(edges) - 1):
                if edges[k] <= s < edges[k + 1]:
                    counts[k] += 1
                    break
    xc = [math.sqrt(edges[k] * edges[k + 1]) for k in range(len(counts)) if counts[k] > 0]
    yc = [counts[k] / (edges[k + 1] - edges[k]) / len(runs) for k in range(len(counts)) if counts[k] > 0]
    b.loglog(xc, yc, "o-", color=col, ms=4, label=f"{label}, P0/P* = {fm_load:.3f}")
for tau, ls in [(1.55, "--"), (1.0, ":")]:
    xs = [2, 2000]
    b.loglog(xs, [30 * x ** -tau for x in xs], ls, color="#888888", lw=1)
    b.text(60, 30 * 60 ** -tau * 2.2, f"m^-{tau}", fontsize=8, color="#666666", va="center")
a.set_xlabel("P0 / P*")
a.set_ylabel("M_max / M_tot (dots: single runs)")
a.set_title("(a) the fall of the largest piece", fontsize=10)
a.legend(fontsize=8)
b.set_xlabel("m (node masses)")
b.set_ylabel("F(m): fragments per unit mass per run")
b.set_title("(b) F(m) at the load nearest each P_c", fontsize=10)
b.legend(fontsize=7, loc="upper right")
fig.tight_layout()
fig.savefig(out, metadata={"Date": None})
