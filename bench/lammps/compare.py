#!/usr/bin/env python3
"""shellfrag against LAMMPS on the same spring network and the same impact loading.

Outside CI. For each node count N:

1. `shellfrag mesh` exports the tessellation; a LAMMPS data file is written from it with the
   same positions, masses (per atom), bonds (one bond type per bond, so that every bond has its
   own stiffness k = E h w / l, computed as sim-core's Model does) and the same initial radial
   velocities v0 x/|x| minus the centre-of-mass velocity (as sim-core's impact loading does).
2. LAMMPS (the PyPI `lammps` wheel, installed in a venv by `--setup`) runs bond_style
   bpm/spring (smooth no, gamma 0, eps_c as ours) with `fix nve` on 1 MPI rank and 1 OpenMP
   thread, with the time step shellfrag derives for this mesh; its wall time is the "Loop time"
   of the timed run in its log.
3. shellfrag's time is that of `shellfrag bench throughput --threads 1`, whose scenes
   "impact, intact" (E0/E* = 0.1, the first --steps steps) and "impact, fragmenting"
   (E0/E* = 1, the --steps steps after the first bond broke) are the two scenes measured here;
   LAMMPS runs the same steps (the fragmenting scene: an untimed run up to the step in which
   shellfrag's first bond breaks, then the timed run).
4. The two are run interleaved A/B/A/B..., best of `--repeat` each.
5. Physics: `shellfrag run` (untimed) and one untimed LAMMPS run of the same steps sample the
   kinetic and elastic energy, the mean radius and the broken bonds every --check-every steps;
   the two are compared (same network, dt and integrator: the same trajectory up to round-off,
   until LAMMPS breaks bonds in compression, which shellfrag's model does not).

Bond-updates per second = live bonds summed over the timed steps / wall time (LAMMPS's live
bonds are interpolated linearly between its thermo samples).
"""

import argparse
import csv
import datetime
import json
import math
import os
import re
import resource
import shutil
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent.parent
LAMMPS_VERSION = "2025.7.22.4.0"

# The material of both codes (sim-core defaults, passed to shellfrag explicitly).
YOUNG = 1.0
THICKNESS = 0.01
DENSITY = 1.0
EPS_C = 0.02
RADIUS = 1.0

# scene -> (E0/E*, the scene of `shellfrag bench throughput` with this load)
SCENES = {
    # Far below breaking: peak strain sqrt(0.1) eps_c = 0.32 eps_c; from t = 0.
    "intact": (0.1, "impact, intact"),
    # The critical load: the break-up comes near a quarter breathing period and breaks about
    # 3/4 of the bonds within a few hundred steps; timed from the first broken bond on.
    "fragmenting": (1.0, "impact, fragmenting"),
}


def log(msg):
    print(msg, file=sys.stderr, flush=True)


def venv_python(venv):
    return venv / "bin" / "python"


def setup_venv(venv):
    if not venv_python(venv).exists():
        log(f"creating {venv}")
        subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    # The [mpi] extra brings the MPICH shared library the wheel links against.
    subprocess.run(
        [str(venv_python(venv)), "-m", "pip", "install", "-q", f"lammps[mpi]=={LAMMPS_VERSION}"],
        check=True,
    )


def lammps_binary(venv):
    """The `lmp` executable of the wheel and the environment it needs (libmpi in venv/lib)."""
    hits = sorted(venv.glob("lib/python*/site-packages/lammps/lmp"))
    if not hits:
        sys.exit(f"no LAMMPS in {venv}: run with --setup first")
    env = dict(os.environ)
    env["LD_LIBRARY_PATH"] = str(venv / "lib") + (
        ":" + env["LD_LIBRARY_PATH"] if env.get("LD_LIBRARY_PATH") else ""
    )
    env["OMP_NUM_THREADS"] = "1"
    return hits[-1], env


def run_measured(cmd, **kw):
    """subprocess.run, returning the share of one core the child got: its CPU time (user +
    system) over its wall time (below 1 when the machine is busy)."""
    r0, t0 = resource.getrusage(resource.RUSAGE_CHILDREN), time.perf_counter()
    subprocess.run(cmd, check=True, **kw)
    r1, t1 = resource.getrusage(resource.RUSAGE_CHILDREN), time.perf_counter()
    cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
    return cpu / (t1 - t0)


def run_shellfrag(exe, args, out):
    cmd = [str(exe), "run", "--threads", "1", "-q", "--out", str(out)]
    for a in args:
        cmd += ["--set", a]
    env = dict(os.environ, RAYON_NUM_THREADS="1")
    subprocess.run(cmd, check=True, env=env)
    summary = json.loads((out / "summary.json").read_text())
    rows = []
    lines = (out / "series.csv").read_text().splitlines()
    head = lines[0].split(",")
    for line in lines[1:]:
        rec = dict(zip(head, line.split(",")))
        rows.append(
            {
                "step": int(rec["step"]),
                "kinetic": float(rec["kinetic"]),
                "elastic": float(rec["elastic"]),
                "mean_radius": float(rec["mean_radius"]),
                "broken": int(rec["broken_bonds"]),
            }
        )
    return summary, rows


def base_settings(nodes, seed):
    return [
        f"nodes={nodes}",
        f"seed={seed}",
        f"radius={RADIUS}",
        f"thickness={THICKNESS}",
        f"young={YOUNG}",
        f"density={DENSITY}",
        f"breaking_strain={EPS_C}",
        "damping=0",
        "quiet_time=1e5",
    ]


def write_lammps_data(path, mesh, v0):
    """Atoms (bpm/sphere, diameter 0 = point mass, so `density` is the mass), one bond type per
    bond with its own k, and the initial velocities."""
    pos = mesh["positions"]
    mass = mesh["masses"]
    bonds = mesh["bonds"]
    n = len(pos)
    # Velocities exactly as sim-core's impact loading: v0 x/|x|, then minus the centre-of-mass
    # velocity (same summation order).
    vel = []
    for p in pos:
        r = math.sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2])
        vel.append([v0 * p[0] / r, v0 * p[1] / r, v0 * p[2] / r])
    total = 0.0
    for m in mass:
        total += m
    mom = [0.0, 0.0, 0.0]
    for vi, m in zip(vel, mass):
        for k in range(3):
            mom[k] += m * vi[k]
    for vi in vel:
        for k in range(3):
            vi[k] -= mom[k] / total
    # k = E h w / l (sim-core model.rs: young * thickness * w / l, same operation order).
    stiff = [YOUNG * THICKNESS * w / l for w, l in zip(mesh["dual_lengths"], mesh["rest_lengths"])]
    ext = 1.5 * RADIUS
    out = [
        "shellfrag mesh -> LAMMPS (bench/lammps/compare.py)",
        "",
        f"{n} atoms",
        "1 atom types",
        f"{len(bonds)} bonds",
        f"{len(bonds)} bond types",
        "",
        f"{-ext!r} {ext!r} xlo xhi",
        f"{-ext!r} {ext!r} ylo yhi",
        f"{-ext!r} {ext!r} zlo zhi",
        "",
        "Atoms # bpm/sphere",
        "",
    ]
    # id molecule type diameter density x y z
    out += [f"{i + 1} 1 1 0 {m!r} {p[0]!r} {p[1]!r} {p[2]!r}" for i, (m, p) in enumerate(zip(mass, pos))]
    out += ["", "Velocities", ""]
    out += [f"{i + 1} {v[0]!r} {v[1]!r} {v[2]!r} 0 0 0" for i, v in enumerate(vel)]
    out += ["", "Bonds", ""]
    out += [f"{b + 1} {b + 1} {i + 1} {j + 1}" for b, (i, j) in enumerate(bonds)]
    path.write_text("\n".join(out) + "\n")
    # bond_style bpm/spring can only be set once the box exists, so its coefficients cannot be
    # read from the data file: one bond_coeff command per bond type instead.
    coeffs = [f"bond_coeff {b + 1} {k!r} {EPS_C!r} 0.0" for b, k in enumerate(stiff)]
    path.with_suffix(".coeffs").write_text("\n".join(coeffs) + "\n")


def lammps_input(data, dt, warm, end, every, l_mean):
    """Input script: run `warm` steps (not timed), then `end - warm` steps (timed: the last Loop
    time of the log). warm = 0 is one run."""
    # No pair forces in the model; bpm/spring needs a pair style, so `zero` with a cutoff far
    # below the shortest bond (poisson-disk placement: >= 0.5 sqrt(4 pi R^2 / N)). The skin is
    # half a bond length, so neighbour lists (and with them the bond list) are rebuilt only
    # every ~100 steps; bins of two bond lengths keep the bin count small on a hollow shell.
    # Atom sorting is off: the atoms keep shellfrag's Hilbert order, which is local already.
    # One rank and a non-periodic box: no ghost atoms, so the communication cutoff (set to
    # LAMMPS's bond-length estimate to silence its warning) costs nothing.
    runs = (f"run {warm}\n" if warm else "") + f"run {end - warm}\n"
    return f"""units si
atom_style bpm/sphere
boundary s s s
newton on off
comm_modify vel yes cutoff {8.0 * l_mean!r}
atom_modify map array sort 0 0.0
special_bonds lj 0 1 1 coul 1 1 1
read_data {data}.data
bond_style bpm/spring smooth no break yes
include {data}.coeffs
pair_style zero {0.05 * l_mean!r}
pair_coeff * *
neighbor {0.5 * l_mean!r} bin
neigh_modify every 1 delay 0 check yes binsize {2.0 * l_mean!r}
timestep {dt!r}
fix 1 all nve
variable r atom sqrt(x*x+y*y+z*z)
compute rmean all reduce ave v_r
compute nb all nbond/atom
compute nbsum all reduce sum c_nb
thermo_style custom step ke pe c_rmean c_nbsum
thermo_modify format float %.17g norm no lost error
thermo {every}
{runs}"""


def run_lammps(lmp, env, workdir, infile, logname):
    """Runs LAMMPS; returns the last run's Loop time and step count and the thermo samples."""
    logf = workdir / logname
    share = run_measured([str(lmp), "-in", str(infile), "-log", str(logf), "-screen", "none"],
                         env=env, cwd=workdir)
    text = logf.read_text()
    loops = re.findall(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps", text)
    if not loops:
        sys.exit(f"no Loop time in {logf}")
    loop, procs, steps = float(loops[-1][0]), int(loops[-1][1]), int(loops[-1][2])
    if procs != 1:
        sys.exit(f"LAMMPS ran on {procs} procs")
    omp = re.findall(r"([0-9.]+)% CPU use with (\d+) MPI tasks x (\d+) OpenMP threads", text)
    if not omp or omp[-1][1:] != ("1", "1"):
        sys.exit(f"LAMMPS did not run on 1 MPI task x 1 OpenMP thread: {omp}")
    # The share of the loop in the bond forces, and LAMMPS's own CPU use (below 100 % when the
    # machine is shared).
    bond = re.findall(r"^Bond +\|.*\| +([0-9.]+)$", text, re.M)
    info = {"cpu_use_percent": float(omp[-1][0]), "process_cpu_share": share,
            "bond_percent": float(bond[-1]) if bond else None}
    rows = {}
    for line in text.splitlines():
        f = line.split()
        if len(f) != 5 or not f[0].isdigit():
            continue
        try:
            vals = [float(x) for x in f[1:]]
        except ValueError:
            continue
        rows[int(f[0])] = {
            "step": int(f[0]),
            "kinetic": vals[0],
            "elastic": vals[1],
            "mean_radius": vals[2],
            "live": int(round(vals[3])) // 2,
        }
    return loop, steps, [rows[k] for k in sorted(rows)], info


def bond_steps(samples, start, stop):
    """Live bonds summed over the steps start .. stop-1, interpolated linearly between samples
    [(step, live)] (held constant after the last one)."""
    total = 0
    for (s0, l0), (s1, l1) in zip(samples, samples[1:]):
        for s in range(max(s0, start), min(s1, stop)):
            total += l0 + (l1 - l0) * (s - s0) / (s1 - s0)
    last_s, last_l = samples[-1]
    total += max(0, stop - max(last_s, start)) * last_l
    return total


def compare_samples(ours, theirs, n_bonds):
    """Deviations at the common sample steps: the largest over all of them, and the largest over
    the steps up to the last one at which both codes have the same broken bonds (`same_until`).
    KE and elastic energy relative to shellfrag's largest value, the mean radius relative to R."""
    by_step = {r["step"]: r for r in theirs}
    scale = {"kinetic": max(r["kinetic"] for r in ours),
             "elastic": max(max(r["elastic"] for r in ours), 1e-300), "mean_radius": RADIUS}
    every = {k: 0.0 for k in scale}
    agreeing = {k: 0.0 for k in scale}
    same_until, diverged, samples = None, False, 0
    for r in ours:
        t = by_step.get(r["step"])
        if t is None:
            continue
        samples += 1
        diverged |= r["broken"] != n_bonds - t["live"]
        for k in scale:
            d = abs(r[k] - t[k]) / scale[k]
            every[k] = max(every[k], d)
            if not diverged:
                agreeing[k] = max(agreeing[k], d)
        if not diverged:
            same_until = r["step"]
    return {"all": every, "agreeing": agreeing, "same_until": same_until, "samples": samples}


def ours_settings(nodes, seed, ratio_e, stop, every, dt, transit):
    return base_settings(nodes, seed) + [
        f"loading.energy_ratio={ratio_e!r}",
        # stop - 1/2 so that the loop ends after `stop` steps; shellfrag then runs one more (the
        # final diagnostic step), which its wall time and bond-updates include.
        f"max_time={(stop - 0.5) * dt / transit!r}",
        # A hair under `every` steps, so that the samples land on the multiples of it.
        f"sample_interval={(every - 1e-3) * dt / transit!r}",
    ]


def bench_ours(exe, nodes, steps, csv_path):
    """One `shellfrag bench throughput` on 1 thread; returns {scene name: bond-updates/s}."""
    share = run_measured([str(exe), "bench", "throughput", "--nodes", str(nodes), "--threads",
                          "1", "--steps", str(steps), "--repeat", "1", "--csv", str(csv_path)],
                         stdout=subprocess.DEVNULL, env=dict(os.environ, RAYON_NUM_THREADS="1"))
    # By column name: the table gains columns now and then.
    with open(csv_path, newline="") as f:
        rates = {row["scene"]: float(row["bond_updates_per_s"]) for row in csv.DictReader(f)}
    return rates, share


def measure_nodes(a, exe, lmp, lenv, wd, mesh, dt, units):
    """Both scenes at one node count: physics runs, then the interleaved timing."""
    n_bonds = len(mesh["bonds"])
    nodes = mesh["nodes"]
    l_mean = sum(mesh["rest_lengths"]) / n_bonds
    every, steps = a.sample_every, a.steps
    transit = units["transit_time"]
    scenes = {}
    for scene in a.scenes.split(","):
        ratio_e, bench_name = SCENES[scene]
        v0 = units["v_star"] * math.sqrt(ratio_e)
        if scene == "intact":
            warm, stop, sample = 0, steps, math.gcd(every, a.check_every)
        else:
            # Samples every step locate the step in which the first bond breaks (the break-up
            # of E0/E* = 1 comes near a quarter breathing period T/4); then the timed steps.
            stop = math.ceil(0.3 * units["breathing_period"] / dt) + steps
            sample = 1
        s, rows = run_shellfrag(exe, ours_settings(nodes, a.seed, ratio_e, stop, sample, dt,
                                                   transit), wd / f"ours-{scene}")
        if abs(s["load"]["velocity"] - v0) > 1e-12 * v0 or s["dt"] != dt:
            sys.exit("shellfrag's v0 or dt differ from the LAMMPS input")
        if scene != "intact":
            k = next((k for k, r in enumerate(rows) if r["broken"] > 0), None)
            if k is None or k == 0 or rows[k - 1]["step"] != rows[k]["step"] - 1:
                sys.exit(f"{scene}: could not locate the step of the first broken bond")
            warm = rows[k]["step"]
            if warm + steps > stop:
                sys.exit(f"{scene}: the first bond broke at step {warm}, too late for {stop} steps")
        write_lammps_data(wd / f"{scene}.data", mesh, v0)
        infile = wd / f"in.{scene}"
        infile.write_text(lammps_input(scene, dt, warm, warm + steps, every, l_mean))
        # The physics check: one untimed LAMMPS run of the same steps with samples every
        # --check-every steps (shellfrag's run above samples every step, or every `every`).
        check = wd / f"in.{scene}.check"
        check.write_text(lammps_input(scene, dt, warm, warm + steps, a.check_every, l_mean))
        _, _, rows_check, _ = run_lammps(lmp, lenv, wd, check, f"log.{scene}.check")
        log(f"N={nodes} {scene}: {n_bonds} bonds, dt={dt:.6g}, v0={v0:.6g}, "
            f"timed steps {warm + 1} .. {warm + steps}")
        scenes[scene] = {"ratio_e": ratio_e, "bench": bench_name, "v0": v0, "warm": warm,
                         "infile": infile, "rows_ours": rows, "rows_check": rows_check,
                         "ours": [], "ours_share": [], "lammps": [],
                         "info": []}
    for rep in range(a.repeat):
        rates, share = bench_ours(exe, nodes, steps, wd / "bench.csv")
        for scene, sc in scenes.items():
            sc["ours"].append(rates[sc["bench"]])
            sc["ours_share"].append(share)
            loop, lsteps, rows, info = run_lammps(lmp, lenv, wd, sc["infile"], f"log.{scene}")
            if lsteps != steps:
                sys.exit(f"LAMMPS timed {lsteps} steps, expected {steps}")
            live = bond_steps([(r["step"], r["live"]) for r in rows], sc["warm"] + 1,
                              sc["warm"] + steps + 1)
            sc["lammps"].append(live / loop)
            sc["info"].append(info)
            sc["rows_lammps"], sc["live"] = rows, live / steps
            log(f"  rep {rep + 1} {scene}: shellfrag {sc['ours'][-1]:.3e}/s (process got "
                f"{100 * share:.0f} % of a core), LAMMPS {sc['lammps'][-1]:.3e}/s ({loop:.3f} s, "
                f"{info['cpu_use_percent']:.0f} % CPU use in the loop, "
                f"{info['bond_percent']:.0f} % in Bond)")
    out = []
    for scene, sc in scenes.items():
        rows_ours = sc["rows_ours"]
        dev = compare_samples(rows_ours, sc["rows_check"], n_bonds)
        last = sc["rows_check"][-1]["step"]
        broken_ours = [r["broken"] for r in rows_ours if r["step"] <= last][-1]
        out.append({
            "nodes": nodes, "bonds": n_bonds, "scene": scene, "energy_ratio": sc["ratio_e"],
            "dt": dt, "v0": sc["v0"], "timed_steps": [sc["warm"] + 1, sc["warm"] + steps],
            "ours_rate": max(sc["ours"]), "ours_rates": sc["ours"],
            "ours_cpu_share": sc["ours_share"],
            "cpu_share_best": [sc["ours_share"][sc["ours"].index(max(sc["ours"]))],
                               sc["info"][sc["lammps"].index(max(sc["lammps"]))]
                               ["cpu_use_percent"] / 100],
            "lammps_rate": max(sc["lammps"]), "lammps_rates": sc["lammps"],
            "lammps_info": sc["info"],
            "ratio": max(sc["ours"]) / max(sc["lammps"]),
            "mean_live_bonds_lammps": sc["live"],
            "broken_ours": broken_ours, "broken_lammps": n_bonds - sc["rows_check"][-1]["live"],
            "last_step": last,
            "deviation": dev,
            "samples": {"ours": rows_ours, "lammps": sc["rows_check"]},
        })
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--nodes", default="100000", help="comma-separated node counts")
    ap.add_argument("--seed", type=int, default=1, help="(shellfrag bench uses seed 1)")
    ap.add_argument("--scenes", default="intact,fragmenting")
    ap.add_argument("--steps", type=int, default=300, help="timed steps of each scene")
    ap.add_argument("--sample-every", type=int, default=50,
                    help="steps between LAMMPS's thermo samples")
    ap.add_argument("--check-every", type=int, default=5,
                    help="steps between the samples of the physics check")
    ap.add_argument("--repeat", type=int, default=3, help="runs of each code, best is reported")
    ap.add_argument("--shellfrag", type=Path,
                    help="the shellfrag binary to measure (default: cargo build --release in this "
                    "checkout, then a copy of the binary in the workdir)")
    ap.add_argument("--venv", type=Path, default=HERE / ".venv")
    ap.add_argument("--setup", action="store_true",
                    help="create the venv and pip install lammps first")
    ap.add_argument("--workdir", type=Path, default=HERE / "work")
    ap.add_argument("--json", type=Path, help="write all results (and the samples) here")
    ap.add_argument("--tolerance", type=float, default=1e-9,
                    help="largest deviation accepted as the same physics, over the samples "
                    "up to the last one with the same broken bonds (all of them, intact)")
    a = ap.parse_args()
    if a.seed != 1:
        sys.exit("shellfrag bench throughput measures seed 1")

    if a.setup:
        setup_venv(a.venv)
    lmp, lenv = lammps_binary(a.venv)
    a.workdir.mkdir(parents=True, exist_ok=True)
    if a.shellfrag is None:
        # A target dir may be shared with other checkouts, whose builds replace the binary:
        # build this checkout's and measure a private copy.
        subprocess.run(["cargo", "build", "--release", "--bin", "shellfrag"], check=True, cwd=REPO)
        target = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
        a.shellfrag = a.workdir / "shellfrag"
        shutil.copy2(target / "release" / "shellfrag", a.shellfrag)
    if not a.shellfrag.exists():
        sys.exit(f"{a.shellfrag} not found")
    started = datetime.datetime.now(datetime.timezone.utc)
    load0 = os.getloadavg()
    t0 = time.time()
    results = []
    for nodes in [int(x) for x in a.nodes.split(",")]:
        wd = a.workdir / f"n{nodes}"
        wd.mkdir(exist_ok=True)
        mesh_file = wd / "mesh.json"
        subprocess.run([str(a.shellfrag), "mesh", "--nodes", str(nodes), "--seed", str(a.seed),
                        "--radius", repr(RADIUS), "--areal-density", repr(DENSITY * THICKNESS),
                        "--out", str(mesh_file)], check=True)
        mesh = json.loads(mesh_file.read_text())
        # dt and the natural units from a shellfrag run of (almost) no time.
        probe, _ = run_shellfrag(a.shellfrag, base_settings(nodes, a.seed) + ["max_time=1e-12"],
                                 wd / "probe")
        if probe["n_bonds"] != len(mesh["bonds"]) or probe["n_nodes"] != len(mesh["positions"]):
            sys.exit("shellfrag run and shellfrag mesh built different networks")
        results += measure_nodes(a, a.shellfrag, lmp, lenv, wd, mesh, probe["dt"],
                                 probe["natural_units"])
    load1 = os.getloadavg()
    print(f"shellfrag (bench throughput) vs LAMMPS {LAMMPS_VERSION} (PyPI wheel; bond_style "
          f"bpm/spring, fix nve), 1 thread / 1 MPI rank each, best of {a.repeat}, interleaved")
    print(f"{started:%Y-%m-%d %H:%M} UTC, {os.cpu_count()} cores, load average {load0[0]:.2f} "
          f"at start, {load1[0]:.2f} at end, {time.time() - t0:.0f} s")
    print()
    print("| N | scene | timed steps | LAMMPS mean live bonds | shellfrag bond-updates/s | "
          "LAMMPS bond-updates/s | ratio | CPU share of the best runs | "
          "max dev. KE / elastic / mean radius | "
          "same broken bonds up to step: max dev. there | broken at the end: shellfrag / LAMMPS |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    ok = True
    for r in results:
        d = r["deviation"]
        lo, hi = r["timed_steps"]
        dev = " / ".join(f"{d['all'][k]:.1e}" for k in ("kinetic", "elastic", "mean_radius"))
        agree = max(d["agreeing"].values())
        print(f"| {r['nodes']} | {r['scene']} (E0/E* = {r['energy_ratio']:g}) | {lo} .. {hi} | "
              f"{r['mean_live_bonds_lammps']:.4g} | {r['ours_rate']:.3e} | "
              f"{r['lammps_rate']:.3e} | **{r['ratio']:.2f}** | "
              f"{100 * r['cpu_share_best'][0]:.0f} % / {100 * r['cpu_share_best'][1]:.0f} % | {dev} | "
              f"{d['same_until']}: {agree:.1e} | {r['broken_ours']} / {r['broken_lammps']} |")
        if agree > a.tolerance or (r["scene"] == "intact" and d["same_until"] != r["last_step"]):
            ok = False
    print()
    print(f"max dev.: largest difference over the samples (every {a.check_every} steps and at "
          "the ends of LAMMPS's runs), relative to shellfrag's largest value (KE, elastic) "
          "or to R (mean radius); 'there': the largest of the three over the samples up to the "
          "last one at which both codes have broken the same number of bonds. CPU share: of "
          "one core, shellfrag's bench process (CPU time / wall time, setup and all four bench "
          "scenes included) / LAMMPS's loop (its log's 'CPU use'); below 100 % the machine was "
          "busy and that code's figure is low.")
    if a.json:
        a.json.write_text(json.dumps({"started": started.isoformat(), "load": [load0, load1],
                                      "results": results}, indent=1))
    if not ok:
        print(f"FAIL: the intact samples differ by more than {a.tolerance:g}")
        sys.exit(1)


if __name__ == "__main__":
    main()
