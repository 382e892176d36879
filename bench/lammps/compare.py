#!/usr/bin/env python3
"""shellfrag against LAMMPS on the same spring network and the same impact loading.

Outside CI. For each node count N and scene (intact shell, breaking shell):

1. `shellfrag mesh` exports the tessellation; a LAMMPS data file is written from it with the
   same positions, masses (per atom), bonds (one bond type per bond, so that every bond has its
   own stiffness k = E h w / l, computed as sim-core's Model does) and the same initial radial
   velocities v0 x/|x| minus the centre-of-mass velocity (as sim-core's impact loading does).
2. LAMMPS (the PyPI `lammps` wheel, installed in a venv by `--setup`) runs bond_style
   bpm/spring (smooth no, gamma 0, eps_c as ours) with `fix nve` on 1 MPI rank and 1 OpenMP
   thread, with the time step shellfrag derives for this mesh; its run-loop wall time is the
   "Loop time" line of its log.
3. `shellfrag run --threads 1` runs the same steps; its wall time is `wall_s` of summary.json
   (the time loop only, mesh and model setup excluded).
4. The two are run interleaved A/B/A/B..., best of `--repeat` each. Both sample the energies and
   the mean radius every `--sample-every` steps; the samples of the two codes are compared (the
   same network, dt and integrator give the same trajectory up to round-off at early times).

Bond-updates per second = live bonds summed over the steps / wall time, for both codes (the
live-bond count between two samples is interpolated linearly).
"""

import argparse
import datetime
import json
import math
import os
import platform
import re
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

# scene name -> (E0/E*, how the step count is chosen)
SCENES = {
    # Far below breaking: peak strain sqrt(0.1) eps_c = 0.32 eps_c.
    "intact": 0.1,
    # v0 = 2 v*: the ideal shell reaches eps_c at T/12 (T the breathing period); running to T/6
    # covers the intact start, the break-up (most bonds break) and flying fragments.
    "breaking": 4.0,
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


def lammps_input(data, dt, steps, every, l_mean):
    # No pair forces in the model; bpm/spring needs a pair style, so `zero` with a cutoff far
    # below the shortest bond (poisson-disk placement: >= 0.5 sqrt(4 pi R^2 / N)). The skin is
    # half a bond length, so neighbour lists (and with them the bond list) are rebuilt only
    # every ~100 steps; bins of two bond lengths keep the bin count small on a hollow shell.
    # Atom sorting is off: the atoms keep shellfrag's Hilbert order, which is local already.
    return f"""units si
atom_style bpm/sphere
boundary s s s
newton on off
comm_modify vel yes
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
run {steps}
"""


def run_lammps(lmp, env, workdir, infile, logname):
    logf = workdir / logname
    subprocess.run(
        [str(lmp), "-in", str(infile), "-log", str(logf), "-screen", "none"],
        check=True,
        env=env,
        cwd=workdir,
    )
    text = logf.read_text()
    m = re.search(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps", text)
    if not m:
        sys.exit(f"no Loop time in {logf}")
    loop, procs, steps = float(m.group(1)), int(m.group(2)), int(m.group(3))
    if procs != 1:
        sys.exit(f"LAMMPS ran on {procs} procs")
    omp = re.search(r"using (\d+) OpenMP thread", text)
    if omp and int(omp.group(1)) != 1:
        sys.exit(f"LAMMPS used {omp.group(1)} OpenMP threads")
    rows = []
    block = text[: m.start()].rsplit("   Step", 1)[-1].splitlines()[1:]
    for line in block:
        f = line.split()
        if len(f) != 5:
            continue
        rows.append(
            {
                "step": int(f[0]),
                "kinetic": float(f[1]),
                "elastic": float(f[2]),
                "mean_radius": float(f[3]),
                "live": int(round(float(f[4]))) // 2,
            }
        )
    return loop, steps, rows


def bond_steps(samples, steps):
    """Live bonds summed over steps 0..steps-1, interpolating linearly between samples
    [(step, live)]."""
    total = 0.0
    for (s0, l0), (s1, l1) in zip(samples, samples[1:]):
        if s0 >= steps:
            break
        s1c = min(s1, steps)
        # sum over s in [s0, s1c) of l0 + (l1 - l0) (s - s0) / (s1 - s0)
        k = s1c - s0
        total += k * l0 + (l1 - l0) * (k * (k - 1) / 2) / (s1 - s0)
    last_s, last_l = samples[-1]
    if last_s < steps:
        total += (steps - last_s) * last_l
    return total


def compare_samples(ours, theirs, n_bonds):
    """Largest deviations over the common sample steps."""
    by_step = {r["step"]: r for r in theirs}
    worst = {"kinetic": 0.0, "elastic": 0.0, "mean_radius": 0.0, "broken": 0, "steps": 0}
    scale_ke = max(r["kinetic"] for r in ours)
    scale_el = max(max(r["elastic"] for r in ours), 1e-300)
    for r in ours:
        t = by_step.get(r["step"])
        if t is None:
            continue
        worst["steps"] += 1
        worst["kinetic"] = max(worst["kinetic"], abs(r["kinetic"] - t["kinetic"]) / scale_ke)
        worst["elastic"] = max(worst["elastic"], abs(r["elastic"] - t["elastic"]) / scale_el)
        worst["mean_radius"] = max(
            worst["mean_radius"], abs(r["mean_radius"] - t["mean_radius"]) / RADIUS
        )
        worst["broken"] = max(worst["broken"], abs(r["broken"] - (n_bonds - t["live"])))
    return worst


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--nodes", default="100000", help="comma-separated node counts")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--scenes", default="intact,breaking")
    ap.add_argument("--steps", type=int, default=400, help="steps of the intact scene")
    ap.add_argument("--sample-every", type=int, default=50, help="steps between samples")
    ap.add_argument("--repeat", type=int, default=3, help="runs of each code, best is reported")
    ap.add_argument("--shellfrag", type=Path,
                    default=Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target")) / "release" / "shellfrag")
    ap.add_argument("--venv", type=Path, default=HERE / ".venv")
    ap.add_argument("--setup", action="store_true", help="create the venv and pip install lammps first")
    ap.add_argument("--workdir", type=Path, default=HERE / "work")
    ap.add_argument("--json", type=Path, help="write all results here")
    ap.add_argument("--tolerance", type=float, default=1e-6,
                    help="largest relative deviation of the intact samples accepted as 'same physics'")
    a = ap.parse_args()

    if a.setup:
        setup_venv(a.venv)
    lmp, lenv = lammps_binary(a.venv)
    if not a.shellfrag.exists():
        sys.exit(f"{a.shellfrag} not found: cargo build --release --bin shellfrag (or --shellfrag PATH)")
    a.workdir.mkdir(parents=True, exist_ok=True)
    started = datetime.datetime.now(datetime.timezone.utc)
    load0 = os.getloadavg()
    results = []
    for nodes in [int(x) for x in a.nodes.split(",")]:
        wd = a.workdir / f"n{nodes}"
        wd.mkdir(exist_ok=True)
        mesh_file = wd / "mesh.json"
        subprocess.run([str(a.shellfrag), "mesh", "--nodes", str(nodes), "--seed", str(a.seed),
                        "--radius", str(RADIUS), "--areal-density", repr(DENSITY * THICKNESS),
                        "--out", str(mesh_file)], check=True)
        mesh = json.loads(mesh_file.read_text())
        n_bonds = len(mesh["bonds"])
        l_mean = sum(mesh["rest_lengths"]) / n_bonds
        # dt and the natural units from a shellfrag run of (almost) no time.
        probe, _ = run_shellfrag(a.shellfrag, base_settings(nodes, a.seed) + ["max_time=1e-12"], wd / "probe")
        dt = probe["dt"]
        units = probe["natural_units"]
        if probe["n_bonds"] != n_bonds or probe["n_nodes"] != len(mesh["positions"]):
            sys.exit("shellfrag run and shellfrag mesh built different networks")
        for scene in a.scenes.split(","):
            ratio_e = SCENES[scene]
            v0 = units["v_star"] * math.sqrt(ratio_e)
            if scene == "intact":
                steps = a.steps
            else:
                steps = math.ceil(units["breathing_period"] / 6.0 / dt)
            steps = max(a.sample_every, steps // a.sample_every * a.sample_every)
            data = wd / f"{scene}.data"
            write_lammps_data(data, mesh, v0)
            infile = wd / f"in.{scene}"
            infile.write_text(lammps_input(scene, dt, steps, a.sample_every, l_mean))
            t = units["transit_time"]
            ours_set = base_settings(nodes, a.seed) + [
                f"loading.energy_ratio={ratio_e!r}",
                # steps - 1/2 so the loop stops after `steps` steps; shellfrag then runs one more
                # (the final diagnostic step), counted in its bond-updates.
                f"max_time={(steps - 0.5) * dt / t!r}",
                # A hair under `every` steps so that samples land on multiples of it.
                f"sample_interval={(a.sample_every - 1e-3) * dt / t!r}",
            ]
            best = {"ours": None, "lammps": None}
            log(f"N={nodes} {scene}: {n_bonds} bonds, dt={dt:.6g}, v0={v0:.6g}, {steps} steps")
            for rep in range(a.repeat):
                s, ours_rows = run_shellfrag(a.shellfrag, ours_set, wd / f"ours-{scene}")
                if abs(s["load"]["velocity"] - v0) > 1e-12 * v0 or s["dt"] != dt:
                    sys.exit("shellfrag's v0 or dt differ from the LAMMPS input")
                samples = [(r["step"], n_bonds - r["broken"]) for r in ours_rows]
                ours_bs = bond_steps(samples, s["steps"])
                ours_rate = ours_bs / s["wall_s"]
                loop, lsteps, lrows = run_lammps(lmp, lenv, wd, infile, f"log.{scene}")
                lam_bs = bond_steps([(r["step"], r["live"]) for r in lrows], lsteps)
                lam_rate = lam_bs / loop
                log(f"  rep {rep + 1}: ours {s['wall_s']:.3f} s ({ours_rate:.3e}/s), "
                    f"LAMMPS {loop:.3f} s ({lam_rate:.3e}/s)")
                if best["ours"] is None or ours_rate > best["ours"]["rate"]:
                    best["ours"] = {"rate": ours_rate, "wall_s": s["wall_s"], "steps": s["steps"],
                                    "bond_steps": ours_bs, "rows": ours_rows,
                                    "broken": s["broken_bonds"]}
                if best["lammps"] is None or lam_rate > best["lammps"]["rate"]:
                    best["lammps"] = {"rate": lam_rate, "wall_s": loop, "steps": lsteps,
                                      "bond_steps": lam_bs, "rows": lrows}
            dev = compare_samples(best["ours"]["rows"], best["lammps"]["rows"], n_bonds)
            res = {
                "nodes": nodes, "bonds": n_bonds, "scene": scene, "energy_ratio": ratio_e,
                "dt": dt, "v0": v0, "steps": steps,
                "ours_rate": best["ours"]["rate"], "ours_wall_s": best["ours"]["wall_s"],
                "ours_steps": best["ours"]["steps"],
                "lammps_rate": best["lammps"]["rate"], "lammps_wall_s": best["lammps"]["wall_s"],
                "lammps_steps": best["lammps"]["steps"],
                "ratio": best["ours"]["rate"] / best["lammps"]["rate"],
                "mean_live_bonds": best["ours"]["bond_steps"] / best["ours"]["steps"],
                "broken_ours": best["ours"]["rows"][-1]["broken"],
                "broken_lammps": n_bonds - best["lammps"]["rows"][-1]["live"],
                "deviation": dev,
                "samples": {"ours": best["ours"]["rows"], "lammps": best["lammps"]["rows"]},
            }
            results.append(res)
    load1 = os.getloadavg()
    print(f"shellfrag vs LAMMPS {LAMMPS_VERSION} (PyPI wheel, bond_style bpm/spring, fix nve), "
          f"1 thread / 1 MPI rank each, best of {a.repeat}, interleaved")
    print(f"{started:%Y-%m-%d %H:%M} UTC, {platform.processor() or platform.machine()}, "
          f"load average {load0[0]:.2f} at start, {load1[0]:.2f} at end")
    print()
    print("| N | scene | steps | mean live bonds | ours bond-updates/s | LAMMPS bond-updates/s | ratio |"
          " max dev. KE | max dev. elastic | max dev. mean radius | broken ours / LAMMPS |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    ok = True
    for r in results:
        d = r["deviation"]
        print(f"| {r['nodes']} | {r['scene']} (E0/E* = {r['energy_ratio']:g}) | {r['steps']} | "
              f"{r['mean_live_bonds']:.4g} | {r['ours_rate']:.3e} | {r['lammps_rate']:.3e} | "
              f"**{r['ratio']:.2f}** | {d['kinetic']:.1e} | {d['elastic']:.1e} | {d['mean_radius']:.1e} | "
              f"{r['broken_ours']} / {r['broken_lammps']} |")
        if r["scene"] == "intact" and max(d["kinetic"], d["elastic"], d["mean_radius"]) > a.tolerance:
            ok = False
    print()
    print("max dev.: largest difference over the common samples, relative to the largest value of "
          "ours (KE, elastic) or to R (mean radius).")
    if a.json:
        a.json.write_text(json.dumps({"started": started.isoformat(), "load": [load0, load1],
                                      "results": results}, indent=1))
    if not ok:
        print(f"FAIL: intact samples differ by more than {a.tolerance:g}")
        sys.exit(1)


if __name__ == "__main__":
    main()
