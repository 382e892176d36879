#!/usr/bin/env python3
"""shellfrag against LAMMPS on the same network and the same impact loading.

Outside CI. Two bond models (--model):

- spring (default): shellfrag's central springs against `bond_style bpm/spring` with `fix nve`;
- beam: shellfrag's beams (`"bond_model": "beam"`) against `bond_style bpm/rotational` with
  `fix nve/bpm/sphere` (the mapping of stiffnesses, inertia and breaking rules: beams.py).

For each node count N:

1. `shellfrag mesh` exports the tessellation; a LAMMPS data file is written from it with the
   same positions, masses (per atom), bonds (one bond type per bond, so that every bond has its
   own stiffnesses, computed as sim-core's Model does) and the same initial radial velocities
   v0 x/|x| minus the centre-of-mass velocity (as sim-core's impact loading does).
2. LAMMPS (the PyPI `lammps` wheel, installed in a venv by `--setup`) runs on 1 MPI rank and 1
   OpenMP thread, no damping, with the time step shellfrag derives for this mesh; its wall time
   is the "Loop time" of the timed run(s) in its log.
3. shellfrag's time: springs, `shellfrag bench throughput --threads 1`, whose scenes "impact,
   intact" (E0/E* = 0.1, the first --steps steps) and "impact, fragmenting" (E0/E* = 1, the
   --steps steps after the first bond broke) are the two scenes measured here; LAMMPS runs the
   same steps (an untimed run up to the step in which shellfrag's first bond breaks, then the
   timed run). Beams, sim-core's `kernel_rate` example on 1 thread, which times every step from
   t = 0: the intact scene as above, the fragmenting scene from t = 0 to --steps steps after the
   first break, and LAMMPS times the same steps (both its runs).
4. The two are run interleaved A/B/A/B..., best of `--repeat` each.
5. Physics: `shellfrag run` (untimed) and one untimed LAMMPS run of the same steps sample the
   kinetic and elastic energy, the mean radius and the broken bonds every --check-every steps;
   the two are compared. Springs: the same trajectory up to round-off until LAMMPS breaks bonds
   in compression, which shellfrag's model does not. Beams: the intact shell's radial motion is
   pure stretching in both (no shear, bending or torsion by symmetry), so it must agree the
   same way; bpm/rotational tallies no bond energy, so its stretching energy is summed from a
   `dump local` of the bond lengths every --energy-every steps.

Bond-updates per second = live bonds summed over the timed steps / wall time (LAMMPS's live
bonds are interpolated linearly between its thermo samples).
"""

import argparse
import csv
import datetime
import json
import math
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import beams
import lammps_side
from lammps_side import LAMMPS_VERSION, log, run_measured

HERE = Path(__file__).resolve().parent
REPO = HERE.parent.parent

# The material of both codes (sim-core defaults, passed to shellfrag explicitly).
MATERIAL = {"young": 1.0, "thickness": 0.01, "density": 1.0, "eps_c": 0.02, "radius": 1.0,
            # beams: the Poisson ratio and the bending threshold theta_th = 2 eps_c
            "poisson": 0.3, "theta_th": 0.04}

# scene -> (E0/E*, the scene of `shellfrag bench throughput` with this load)
SCENES = {
    # Far below breaking: peak strain sqrt(0.1) eps_c = 0.32 eps_c; from t = 0.
    "intact": (0.1, "impact, intact"),
    # The critical load (of the springs): the break-up comes near a quarter breathing period
    # and breaks about 3/4 of the bonds within a few hundred steps; springs are timed from the
    # first broken bond on, beams from t = 0 (kernel_rate cannot skip ahead).
    "fragmenting": (1.0, "impact, fragmenting"),
}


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
                "rotational": float(rec["rotational"]),
                "mean_radius": float(rec["mean_radius"]),
                "broken": int(rec["broken_bonds"]),
            }
        )
    return summary, rows


def material_config(m):
    """The run config's material fields of the material m (all else is sim-core's default)."""
    cfg = {"radius": m["radius"], "thickness": m["thickness"], "young": m["young"],
           "density": m["density"], "breaking_strain": m["eps_c"], "damping": 0.0,
           "bond_model": m["model"], "cross_section": m["cross_section"]}
    if m["model"] == "beam":
        cfg.update(poisson_ratio=m["poisson"], bending_threshold=m["theta_th"],
                   rotational_damping=0.0)
    return cfg


def base_settings(nodes, seed, mat):
    cfg = dict(material_config(mat), nodes=nodes, seed=seed, quiet_time=1e5)
    return [f"{k}={v}" if isinstance(v, str) else f"{k}={v!r}" for k, v in cfg.items()]


def compare_samples(ours, theirs, n_bonds):
    """Deviations at the common sample steps: the largest over all of them, and the largest over
    the steps up to the last one at which both codes have the same broken bonds (`same_until`).
    KE and elastic energy relative to shellfrag's largest value, the mean radius relative to R.
    A LAMMPS sample without a value (beams: the elastic energy between dumps) is skipped."""
    by_step = {r["step"]: r for r in theirs}
    scale = {"kinetic": max(r["kinetic"] for r in ours),
             "elastic": max(max(r["elastic"] for r in ours), 1e-300),
             "mean_radius": MATERIAL["radius"]}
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
            if k not in t:
                continue
            d = abs(r[k] - t[k]) / scale[k]
            every[k] = max(every[k], d)
            if not diverged:
                agreeing[k] = max(agreeing[k], d)
        if not diverged:
            same_until = r["step"]
    return {"all": every, "agreeing": agreeing, "same_until": same_until, "samples": samples}


def ours_settings(ctx, ratio_e, stop, every):
    dt, transit = ctx["dt"], ctx["units"]["transit_time"]
    return base_settings(ctx["nodes"], ctx["seed"], ctx["mat"]) + [
        f"loading.energy_ratio={ratio_e!r}",
        # stop - 1/2 so that the loop ends after `stop` steps; shellfrag then runs one more (the
        # final diagnostic step), which its wall time and bond-updates include.
        f"max_time={(stop - 0.5) * dt / transit!r}",
        # A hair under `every` steps, so that the samples land on the multiples of it.
        f"sample_interval={(every - 1e-3) * dt / transit!r}",
    ]


def bench_ours(exe, nodes, steps, csv_path):
    """One `shellfrag bench throughput` on 1 thread; returns {scene name: bond-updates/s}."""
    share, _ = run_measured([str(exe), "bench", "throughput", "--nodes", str(nodes), "--threads",
                             "1", "--steps", str(steps), "--repeat", "1", "--csv", str(csv_path)],
                            stdout=subprocess.DEVNULL, env=dict(os.environ, RAYON_NUM_THREADS="1"))
    # By column name: the table gains columns now and then.
    with open(csv_path, newline="") as f:
        rates = {row["scene"]: float(row["bond_updates_per_s"]) for row in csv.DictReader(f)}
    return rates, share


def kernel_rate_ours(exe, ctx, ratio_e, steps):
    """One run of sim-core's kernel_rate example (1 thread, one repetition) of the scene's
    config over its first `steps` steps; returns bond-updates/s and the CPU share."""
    cfg = dict(material_config(ctx["mat"]), nodes=ctx["nodes"], seed=ctx["seed"],
               quiet_time=1e5, loading={"kind": "impact", "energy_ratio": ratio_e})
    share, done = run_measured([str(exe), json.dumps(cfg), str(steps), "1", "1"],
                               stdout=subprocess.PIPE, text=True,
                               env=dict(os.environ, RAYON_NUM_THREADS="1"))
    return float(done.stdout.split()[0]), share


def lammps_scene_input(ctx, scene, warm, end, every, energy_every=None):
    """Writes the scene's LAMMPS input (the data file is written by prepare_scene)."""
    return lammps_side.input_script(scene, ctx["model"], ctx["dt"], warm, end, every,
                                    ctx["l_mean"], energy_every)


def lammps_check(ctx, a, scene, warm, end):
    """The untimed LAMMPS run of the physics check: thermo every --check-every steps; beams also
    the elastic energy every --energy-every steps (of the second run), from dumps."""
    wd = ctx["wd"]
    beam = ctx["model"] == "beam"
    check = wd / f"in.{scene}.check"
    check.write_text(lammps_scene_input(ctx, scene, warm, end, a.check_every,
                                        a.energy_every if beam else None))
    dumps = [wd / f"{scene}.bonds.dump", wd / f"{scene}.atoms.dump"]
    for d in dumps:
        if d.exists():
            d.unlink()
    _, _, rows, _ = lammps_side.run(ctx["lmp"], ctx["lenv"], wd, check, f"log.{scene}.check",
                                    "rotational" if beam else "elastic")
    if beam:
        energies = beams.dump_energies(*dumps, ctx["mesh"]["bonds"], ctx["stiff"], ctx["r0"])
        for r in rows:
            if r["step"] in energies:
                r["elastic"] = energies[r["step"]]
        for d in dumps:
            d.unlink()
    return rows


def prepare_scene(a, ctx, scene):
    """The physics runs of one scene (shellfrag, then LAMMPS) and its timed LAMMPS input."""
    ratio_e, bench_name = SCENES[scene]
    units, dt, steps = ctx["units"], ctx["dt"], a.steps
    v0 = units["v_star"] * math.sqrt(ratio_e)
    if scene == "intact":
        warm, stop, sample = 0, steps, math.gcd(a.sample_every, a.check_every)
    else:
        # Samples every step locate the step in which the first bond breaks (the break-up
        # of E0/E* = 1 comes near a quarter breathing period T/4); then the timed steps.
        stop = math.ceil(0.3 * units["breathing_period"] / dt) + steps
        sample = 1
    s, rows = run_shellfrag(ctx["exe"], ours_settings(ctx, ratio_e, stop, sample),
                            ctx["wd"] / f"ours-{scene}")
    if abs(s["load"]["velocity"] - v0) > 1e-12 * v0 or s["dt"] != dt:
        sys.exit("shellfrag's v0 or dt differ from the LAMMPS input")
    if scene != "intact":
        k = next((k for k, r in enumerate(rows) if r["broken"] > 0), None)
        if k is None or k == 0 or rows[k - 1]["step"] != rows[k]["step"] - 1:
            sys.exit(f"{scene}: could not locate the step of the first broken bond")
        warm = rows[k]["step"]
        if warm + steps > stop:
            sys.exit(f"{scene}: the first bond broke at step {warm}, too late for {stop} steps")
    ctx["stiff"] = lammps_side.write_data(ctx["wd"] / f"{scene}.data", ctx["mesh"], v0,
                                          ctx["mat"])
    infile = ctx["wd"] / f"in.{scene}"
    infile.write_text(lammps_scene_input(ctx, scene, warm, warm + steps, a.sample_every))
    rows_check = lammps_check(ctx, a, scene, warm, warm + steps)
    # Springs time the steps after the first break (bench throughput skips to it); beams
    # (kernel_rate) every step from t = 0, so LAMMPS's Loop times of both runs count.
    first = warm + 1 if ctx["model"] == "spring" or scene == "intact" else 1
    log(f"N={ctx['nodes']} {ctx['model']} {scene}: {ctx['n_bonds']} bonds, dt={dt:.6g}, "
        f"v0={v0:.6g}, first break at step {warm or '-'}, timed steps {first} .. {warm + steps}")
    return {"ratio_e": ratio_e, "bench": bench_name, "v0": v0, "warm": warm, "first": first,
            "infile": infile, "rows_ours": rows, "rows_check": rows_check,
            "ours": [], "ours_share": [], "lammps": [], "lammps_window": [], "info": []}


def time_lammps(ctx, scene, sc, steps):
    """One timed LAMMPS run of the scene: bond-updates/s over the timed steps and over the
    steps after the first break alone (the second run)."""
    loops, lsteps, rows, info = lammps_side.run(ctx["lmp"], ctx["lenv"], ctx["wd"], sc["infile"],
                                                f"log.{scene}", "second")
    if lsteps != steps:
        sys.exit(f"LAMMPS timed {lsteps} steps, expected {steps}")
    live = [(r["step"], r["live"]) for r in rows]
    end = sc["warm"] + steps + 1
    window = lammps_side.bond_steps(live, sc["warm"] + 1, end)
    timed = lammps_side.bond_steps(live, sc["first"], end)
    seconds = loops[-1] if sc["first"] > sc["warm"] else sum(loops)
    sc["lammps"].append(timed / seconds)
    sc["lammps_window"].append(window / loops[-1])
    sc["info"].append(info)
    sc["live"] = window / steps
    return seconds


def time_scenes(a, ctx, scenes):
    """The interleaved timing: each repetition runs shellfrag, then LAMMPS, scene by scene
    (springs: one bench throughput for both scenes)."""
    for rep in range(a.repeat):
        if ctx["model"] == "spring":
            rates, share = bench_ours(ctx["exe"], ctx["nodes"], a.steps, ctx["wd"] / "bench.csv")
        for scene, sc in scenes.items():
            if ctx["model"] == "beam":
                rate, share = kernel_rate_ours(ctx["kernel_rate"], ctx, sc["ratio_e"],
                                               sc["warm"] + a.steps)
            else:
                rate = rates[sc["bench"]]
            sc["ours"].append(rate)
            sc["ours_share"].append(share)
            seconds = time_lammps(ctx, scene, sc, a.steps)
            info = sc["info"][-1]
            log(f"  rep {rep + 1} {scene}: shellfrag {rate:.3e}/s (process got "
                f"{100 * share:.0f} % of a core), LAMMPS {sc['lammps'][-1]:.3e}/s "
                f"({seconds:.3f} s, {info['cpu_use_percent']:.0f} % CPU use in the loop, "
                f"{info['bond_percent']:.0f} % in Bond)")


def rotational_share(rows):
    """Largest rotational kinetic energy over the largest kinetic energy of a run's samples."""
    return max(r.get("rotational", 0.0) for r in rows) / max(r["kinetic"] for r in rows)


def scene_result(ctx, scene, sc, steps):
    rows_ours, rows_check = sc["rows_ours"], sc["rows_check"]
    n_bonds = ctx["n_bonds"]
    last = rows_check[-1]["step"]
    best = max(sc["lammps"])
    return {
        "model": ctx["model"], "nodes": ctx["nodes"], "bonds": n_bonds, "scene": scene,
        "energy_ratio": sc["ratio_e"], "dt": ctx["dt"], "v0": sc["v0"],
        "first_break": sc["warm"] or None,
        "timed_steps": [sc["first"], sc["warm"] + steps],
        "ours_rate": max(sc["ours"]), "ours_rates": sc["ours"], "ours_cpu_share": sc["ours_share"],
        "cpu_share_best": [sc["ours_share"][sc["ours"].index(max(sc["ours"]))],
                           sc["info"][sc["lammps"].index(best)]["cpu_use_percent"] / 100],
        "lammps_rate": best, "lammps_rates": sc["lammps"],
        "lammps_rate_after_first_break": max(sc["lammps_window"]),
        "lammps_info": sc["info"],
        "ratio": max(sc["ours"]) / best,
        "mean_live_bonds_lammps": sc["live"],
        "broken_ours": [r["broken"] for r in rows_ours if r["step"] <= last][-1],
        "broken_lammps": n_bonds - rows_check[-1]["live"],
        "last_step": last,
        "deviation": compare_samples(rows_ours, rows_check, n_bonds),
        "rotational_over_kinetic": [rotational_share(rows_ours), rotational_share(rows_check)],
        "samples": {"ours": rows_ours, "lammps": rows_check},
    }


def measure_nodes(a, ctx):
    """Both scenes at one node count: physics runs, then the interleaved timing."""
    ctx["l_mean"] = sum(ctx["mesh"]["rest_lengths"]) / ctx["n_bonds"]
    ctx["r0"] = beams.rest_lengths_as_lammps(ctx["mesh"])
    scenes = {scene: prepare_scene(a, ctx, scene) for scene in a.scenes.split(",")}
    time_scenes(a, ctx, scenes)
    return [scene_result(ctx, scene, sc, a.steps) for scene, sc in scenes.items()]


def built_binary(cargo_args, name, workdir):
    """Builds with cargo in this checkout and copies the binary into the workdir: a target dir
    may be shared with other checkouts, whose builds replace the binary during the run."""
    subprocess.run(["cargo", "build", "--release"] + cargo_args, check=True, cwd=REPO)
    target = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    copy = workdir / Path(name).name
    shutil.copy2(target / "release" / name, copy)
    return copy


def physics_ok(a, r):
    """The physics check of one scene. Intact: the same trajectory (all samples within
    --tolerance, nothing broken). Fragmenting: springs, within --tolerance while both have
    broken the same bonds; beams, the first break in the same step (before it, up to 10x the strain of
    the intact scene's steps for 4x as many steps let the two beam formulations' finite-strain
    difference, see beams.py, grow beyond the tolerance: 2e-8 R in the mean radius at 10^4)."""
    d = r["deviation"]
    if r["scene"] == "intact":
        return max(d["agreeing"].values()) <= a.tolerance and d["same_until"] == r["last_step"]
    if r["model"] == "beam":
        return d["same_until"] is not None and d["same_until"] >= r["first_break"]
    return max(d["agreeing"].values()) <= a.tolerance


def print_report(a, results, started, loads, seconds):
    beam = a.model == "beam"
    ours = "kernel_rate, beams" if beam else "bench throughput"
    style = "bpm/rotational, fix nve/bpm/sphere" if beam else "bpm/spring, fix nve"
    print(f"shellfrag ({ours}) vs LAMMPS {LAMMPS_VERSION} (PyPI wheel; bond_style {style}), "
          f"1 thread / 1 MPI rank each, best of {a.repeat}, interleaved")
    print(f"{started:%Y-%m-%d %H:%M} UTC, {os.cpu_count()} cores, load average {loads[0][0]:.2f} "
          f"at start, {loads[1][0]:.2f} at end, {seconds:.0f} s")
    print()
    print("| N | scene | timed steps | LAMMPS mean live bonds | shellfrag bond-updates/s | "
          "LAMMPS bond-updates/s | ratio | CPU share of the best runs | "
          "max dev. KE / elastic / mean radius | "
          "same broken bonds up to step: max dev. there | broken at the end: shellfrag / LAMMPS |"
          + (" rotational / translational KE: shellfrag / LAMMPS | LAMMPS after the first "
             "break |" if beam else ""))
    print("|---|---|---|---|---|---|---|---|---|---|---|" + ("---|---|" if beam else ""))
    ok = True
    for r in results:
        d = r["deviation"]
        lo, hi = r["timed_steps"]
        dev = " / ".join(f"{d['all'][k]:.1e}" for k in ("kinetic", "elastic", "mean_radius"))
        agree = max(d["agreeing"].values())
        extra = ""
        if beam:
            rot = " / ".join(f"{x:.1e}" for x in r["rotational_over_kinetic"])
            after = (f"{r['lammps_rate_after_first_break']:.3e}/s from step "
                     f"{r['first_break'] + 1}" if r["first_break"] else "-")
            extra = f" {rot} | {after} |"
        print(f"| {r['nodes']} | {r['scene']} (E0/E* = {r['energy_ratio']:g}) | {lo} .. {hi} | "
              f"{r['mean_live_bonds_lammps']:.4g} | {r['ours_rate']:.3e} | "
              f"{r['lammps_rate']:.3e} | **{r['ratio']:.2f}** | "
              f"{100 * r['cpu_share_best'][0]:.0f} % / {100 * r['cpu_share_best'][1]:.0f} % | {dev} | "
              f"{d['same_until']}: {agree:.1e} | {r['broken_ours']} / {r['broken_lammps']} |"
              + extra)
        ok &= physics_ok(a, r)
    print()
    energy = (f"LAMMPS's elastic energy (beams: stretching only) every {a.energy_every} steps"
              if beam else "")
    print(f"max dev.: largest difference over the samples (every {a.check_every} steps and at "
          f"the ends of LAMMPS's runs{'; ' + energy if energy else ''}), relative to "
          "shellfrag's largest value (KE, elastic) or to R (mean radius); 'there': the largest "
          "of the three over the samples up to the last one at which both codes have broken the "
          "same number of bonds. CPU share: of one core, shellfrag's "
          f"{'kernel_rate' if beam else 'bench'} process (CPU time / wall time, setup included) "
          "/ LAMMPS's loop (its log's 'CPU use'); below 100 % the machine was busy and that "
          "code's figure is low.")
    return ok


def export_mesh(exe, nodes, seed, mat, path):
    subprocess.run([str(exe), "mesh", "--nodes", str(nodes), "--seed", str(seed), "--radius",
                    repr(mat["radius"]), "--areal-density", repr(mat["density"] * mat["thickness"]),
                    "--out", str(path)], check=True)
    return json.loads(path.read_text())


def network(a, nodes):
    """The mesh, the material and shellfrag's dt at one node count. Square beams: the mean dual
    edge as every bond's width (cross_section "equal") and as the thickness."""
    wd = a.workdir / f"{a.model}-{a.section}-n{nodes}"
    wd.mkdir(exist_ok=True)
    mat = dict(MATERIAL, model=a.model, cross_section="dual_edge")
    mesh = export_mesh(a.shellfrag, nodes, a.seed, mat, wd / "mesh.json")
    if a.section == "square":
        duals = mesh["dual_lengths"]
        mean = sum(duals) / len(duals)  # sim-core's order of summation
        mat.update(thickness=mean, cross_section="equal")
        mesh = export_mesh(a.shellfrag, nodes, a.seed, mat, wd / "mesh.json")
        mesh["dual_lengths"] = [mean] * len(duals)
    # dt and the natural units from a shellfrag run of (almost) no time.
    probe, _ = run_shellfrag(a.shellfrag, base_settings(nodes, a.seed, mat) + ["max_time=1e-12"],
                             wd / "probe")
    if probe["n_bonds"] != len(mesh["bonds"]) or probe["n_nodes"] != len(mesh["positions"]):
        sys.exit("shellfrag run and shellfrag mesh built different networks")
    if a.model == "beam":
        lo, mid, hi = beams.axis_ratio(mesh, mat["thickness"])
        log(f"N={nodes}: LAMMPS's out-of-plane bending stiffness / shellfrag's, (w/h)^2: "
            f"{lo:.2g} .. {hi:.2g}, median {mid:.2g} (in-plane: the same)")
    return {"model": a.model, "mat": mat, "nodes": nodes, "seed": a.seed, "mesh": mesh,
            "wd": wd, "n_bonds": len(mesh["bonds"]), "dt": probe["dt"],
            "units": probe["natural_units"], "exe": a.shellfrag}


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--model", choices=["spring", "beam"], default="spring",
                    help="shellfrag's bond model and the LAMMPS bond style it is compared with")
    ap.add_argument("--section", choices=["dual_edge", "square"], default="dual_edge",
                    help="beams: the bonds' cross-sections; square: w = h = the mean dual edge "
                    "for every bond, where bpm/rotational's isotropic beam is exact")
    ap.add_argument("--nodes", default="100000", help="comma-separated node counts")
    ap.add_argument("--seed", type=int, default=1, help="(shellfrag bench uses seed 1)")
    ap.add_argument("--scenes", default="intact,fragmenting")
    ap.add_argument("--steps", type=int, default=300, help="timed steps of each scene")
    ap.add_argument("--sample-every", type=int, default=50,
                    help="steps between LAMMPS's thermo samples")
    ap.add_argument("--check-every", type=int, default=5,
                    help="steps between the samples of the physics check")
    ap.add_argument("--energy-every", type=int, default=25,
                    help="beams: steps between LAMMPS's bond dumps for the elastic energy")
    ap.add_argument("--repeat", type=int, default=3, help="runs of each code, best is reported")
    ap.add_argument("--shellfrag", type=Path,
                    help="the shellfrag binary to measure (default: cargo build --release in this "
                    "checkout, then a copy of the binary in the workdir)")
    ap.add_argument("--kernel-rate", type=Path,
                    help="beams: sim-core's kernel_rate example to measure (default: cargo "
                    "build --release -p sim-core --example kernel_rate, then a copy)")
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
    if a.section == "square" and a.model != "beam":
        sys.exit("--section square is for --model beam")
    if a.energy_every % a.check_every:
        sys.exit("--energy-every must be a multiple of --check-every")

    if a.setup:
        lammps_side.setup_venv(a.venv)
    lmp, lenv = lammps_side.lammps_binary(a.venv)
    a.workdir.mkdir(parents=True, exist_ok=True)
    if a.shellfrag is None:
        a.shellfrag = built_binary(["--bin", "shellfrag"], "shellfrag", a.workdir)
    if a.model == "beam" and a.kernel_rate is None:
        a.kernel_rate = built_binary(["-p", "sim-core", "--example", "kernel_rate"],
                                     "examples/kernel_rate", a.workdir)
    for exe in (a.shellfrag, a.kernel_rate):
        if exe is not None and not exe.exists():
            sys.exit(f"{exe} not found")
    started = datetime.datetime.now(datetime.timezone.utc)
    load0 = os.getloadavg()
    t0 = time.time()
    results = []
    for nodes in [int(x) for x in a.nodes.split(",")]:
        ctx = network(a, nodes)
        ctx.update(kernel_rate=a.kernel_rate, lmp=lmp, lenv=lenv)
        results += measure_nodes(a, ctx)
    loads = (load0, os.getloadavg())
    ok = print_report(a, results, started, loads, time.time() - t0)
    if a.json:
        a.json.write_text(json.dumps({"started": started.isoformat(), "model": a.model,
                                      "load": loads, "results": results}, indent=1, default=str))
    if not ok:
        print(f"FAIL: the physics check (tolerance {a.tolerance:g}; see physics_ok)")
        sys.exit(1)


if __name__ == "__main__":
    main()
