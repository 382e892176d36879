"""Where F(m) near E_c bends down, for shells of several thicknesses h (plain Python 3).

For each group of sweep files (one thickness), at the load whose mean M_max/M_tot is nearest
1/2 (among loads with at least 8 realizations): all fragment masses but each run's largest,
in node masses s = m N / M_tot, 5 log bins per decade, F = count / (bin width x realizations),
compensated as c(s) = s^1.35 F(s). The peak s_peak is the bin (from s = 2 on) where c is
largest, refined by the vertex of a parabola in ln c against ln s through it and its
neighbours; the edge s_half is the first bin above the peak of c
(bins from s = 2 on) where c has fallen below half the peak, interpolated in ln c against ln s between
the bins on either side. Errors: 200 bootstrap resamples
of the realizations (16th-84th percentile). If the edge is set by the shell's bending length
sqrt(R h), it is a fixed number of bending areas n_b = N h / (4 R) (a disc of radius sqrt(R h)
over the sphere's 4 pi R^2), whatever h.

Usage: python3 bump.py OUT.svg LABEL:H:FILE.csv[,FILE.csv...] ...
(each FILE.csv with FILE.masses.jsonl beside it; H is h / R).
"""
import csv
import json
import math
import random
import sys
from collections import defaultdict

PER_DECADE = 5
TAU = 1.35


def read(paths):
    """load -> [(masses in node masses, sorted descending, M_max/M_tot)]"""
    runs = defaultdict(list)
    n_nodes = None
    for path in paths:
        rows = {(float(r["load"]), int(r["seed"])): r for r in csv.DictReader(open(path))}
        for line in open(path[: -len(".csv")] + ".masses.jsonl"):
            m = json.loads(line)
            row = rows[(m["load"], m["seed"])]
            n_nodes = m["n_nodes"]
            total = float(row["m_tot"])
            s = sorted((x * n_nodes / total for x in m["masses"]), reverse=True)
            runs[m["load"]].append((s, float(row["m_max_over_m_tot"])))
    return runs, n_nodes


def nearest_half(runs):
    loads = [l for l, r in runs.items() if len(r) >= 8]
    return min(loads, key=lambda l: abs(sum(x[1] for x in runs[l]) / len(runs[l]) - 0.5))


def compensated(sample):
    counts = defaultdict(int)
    for s, _ in sample:
        for x in s[1:]:
            counts[math.floor(math.log10(x) * PER_DECADE + 1e-9)] += 1
    out = []
    for k in sorted(counts):
        lo, hi = 10 ** (k / PER_DECADE), 10 ** ((k + 1) / PER_DECADE)
        centre = math.sqrt(lo * hi)
        f = counts[k] / ((hi - lo) * len(sample))
        if lo >= 1.0 - 1e-9:
            out.append((centre, centre**TAU * f))
    return out


def peak(curve):
    pts = [(math.log(s), math.log(c)) for s, c in curve if s >= 2.0 and c > 0]
    if len(pts) < 3:
        return None
    i = max(range(len(pts)), key=lambda k: pts[k][1])
    if i in (0, len(pts) - 1):
        return math.exp(pts[i][0])
    (x0, y0), (x1, y1), (x2, y2) = pts[i - 1], pts[i], pts[i + 1]
    denom = (x0 - x1) * (x0 - x2) * (x1 - x2)
    a = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / denom
    b = (x2 * x2 * (y0 - y1) + x1 * x1 * (y2 - y0) + x0 * x0 * (y1 - y2)) / denom
    return math.exp(-b / (2 * a)) if a < 0 else math.exp(x1)


def edge(curve):
    pts = [(s, c) for s, c in curve if s >= 2.0]
    if not pts:
        return None
    i_peak = max(range(len(pts)), key=lambda i: pts[i][1])
    half = pts[i_peak][1] / 2
    for (s0, c0), (s1, c1) in zip(pts[i_peak:], pts[i_peak + 1 :]):
        if c1 < half:
            # The crossing, interpolated in ln c against ln s between the two bins.
            t = (math.log(c0) - math.log(half)) / (math.log(c0) - math.log(c1))
            return math.exp(math.log(s0) + t * (math.log(s1) - math.log(s0)))
    return None


def bootstrap(sample, measures, rounds=200, seed=1):
    """The 16th and 84th percentiles of each of `measures` over resampled realizations (one
    compensated curve per resample, shared by the measures)."""
    rng = random.Random(seed)
    values = [[] for _ in measures]
    for _ in range(rounds):
        curve = compensated([rng.choice(sample) for _ in sample])
        for vs, measure in zip(values, measures):
            v = measure(curve)
            if v is not None:
                vs.append(v)
    out = []
    for vs in values:
        vs.sort()
        out.append((vs[int(0.16 * len(vs))], vs[int(0.84 * len(vs)) - 1]) if vs else (None, None))
    return out


def svg(path, groups):
    """Two panels: c(s) against s, and against s / n_b."""
    width, height, pad = 900, 380, 55
    colours = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd"]
    panels = []
    for p, scaled in enumerate([False, True]):
        x0 = p * width / 2
        xs = [
            (s / (g["n_b"] if scaled else 1.0))
            for g in groups
            for s, c in g["curve"]
            if c > 0
        ]
        cs = [c for g in groups for _, c in g["curve"] if c > 0]
        lx = (math.log10(min(xs)), math.log10(max(xs)))
        ly = (math.log10(min(cs)), math.log10(max(cs)))

        def px(v, lx=lx, x0=x0):
            return x0 + pad + (math.log10(v) - lx[0]) / (lx[1] - lx[0]) * (width / 2 - 1.5 * pad)

        def py(v, ly=ly):
            return height - pad - (math.log10(v) - ly[0]) / (ly[1] - ly[0]) * (height - 1.7 * pad)

        parts = [
            f'<rect x="{x0 + pad}" y="{0.7 * pad}" width="{width / 2 - 1.5 * pad}" '
            f'height="{height - 1.7 * pad}" fill="none" stroke="#888"/>'
        ]
        for d in range(math.floor(lx[0]), math.ceil(lx[1]) + 1):
            if lx[0] <= d <= lx[1]:
                parts.append(
                    f'<text x="{px(10**d):.1f}" y="{height - pad + 16}" font-size="11" '
                    f'text-anchor="middle">1e{d}</text>'
                )
        for d in range(math.floor(ly[0]), math.ceil(ly[1]) + 1):
            for mant in (1, 2, 5):
                v = mant * 10.0**d
                if ly[0] <= math.log10(v) <= ly[1]:
                    parts.append(
                        f'<text x="{x0 + pad - 4}" y="{py(v) + 4:.1f}" font-size="10" '
                        f'text-anchor="end">{v:g}</text>'
                    )
        label = "s / n_b (bending areas)" if scaled else "s (node masses)"
        parts.append(
            f'<text x="{x0 + width / 4}" y="{height - 12}" font-size="13" '
            f'text-anchor="middle">{label}</text>'
        )
        parts.append(
            f'<text x="{x0 + 14}" y="{height / 2}" font-size="13" text-anchor="middle" '
            f'transform="rotate(-90 {x0 + 14} {height / 2})">s^{TAU} F(s)</text>'
        )
        for i, g in enumerate(groups):
            scale = g["n_b"] if scaled else 1.0
            pts = " ".join(
                f"{px(s / scale):.1f},{py(c):.1f}" for s, c in g["curve"] if c > 0
            )
            parts.append(
                f'<polyline points="{pts}" fill="none" stroke="{colours[i % 4]}" '
                f'stroke-width="2"/>'
            )
            if g["edge"] is not None:
                ex = px(g["edge"] / scale)
                parts.append(
                    f'<line x1="{ex:.1f}" x2="{ex:.1f}" y1="{0.7 * pad}" y2="{height - pad}" '
                    f'stroke="{colours[i % 4]}" stroke-dasharray="4 3"/>'
                )
            if p == 0:
                parts.append(
                    f'<text x="{x0 + pad + 10}" y="{0.7 * pad + 18 + 16 * i}" font-size="12" '
                    f'fill="{colours[i % 4]}">{g["label"]} (E0/E* = {g["load"]}, '
                    f'{g["realizations"]} runs)</text>'
                )
        panels.append("\n".join(parts))
    body = "\n".join(panels)
    text = (
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
        f'font-family="sans-serif"><rect width="100%" height="100%" fill="white"/>\n{body}\n</svg>\n'
    )
    open(path, "w").write(text)


def main():
    out = sys.argv[1]
    groups = []
    for arg in sys.argv[2:]:
        label, h, files = arg.split(":", 2)
        runs, n = read(files.split(","))
        load = nearest_half(runs)
        sample = runs[load]
        curve = compensated(sample)
        n_b = n * float(h) / 4.0
        e, p = edge(curve), peak(curve)
        (lo, hi), (p_lo, p_hi) = bootstrap(sample, [edge, peak])
        mean_m = sum(x[1] for x in sample) / len(sample)
        groups.append(
            dict(label=label, load=load, realizations=len(sample), curve=curve, edge=e, n_b=n_b)
        )
        fmt = lambda v: "-" if v is None else f"{v:.0f}"
        per_b = lambda v: "-" if v is None else f"{v / n_b:.2f}"
        print(
            f"{label}: h/R {h}, load {load} (mean M_max/M_tot {mean_m:.2f}, {len(sample)} runs), "
            f"n_b {n_b:.1f}; peak s_peak {fmt(p)} ({fmt(p_lo)}-{fmt(p_hi)}) = {per_b(p)} n_b; "
            f"edge s_half {fmt(e)} ({fmt(lo)}-{fmt(hi)}) = {per_b(e)} n_b"
        )
    svg(out, groups)


if __name__ == "__main__":
    main()
