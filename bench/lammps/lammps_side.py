"""The LAMMPS side of compare.py: the venv with the PyPI wheel, the data file and input script
written from shellfrag's mesh, and the run with its log parsed."""

import math
import os
import re
import resource
import subprocess
import sys
import time

import beams

LAMMPS_VERSION = "2025.7.22.4.0"


def log(msg):
    print(msg, file=sys.stderr, flush=True)


def setup_venv(venv):
    python = venv / "bin" / "python"
    if not python.exists():
        log(f"creating {venv}")
        subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    # The [mpi] extra brings the MPICH shared library the wheel links against.
    subprocess.run([str(python), "-m", "pip", "install", "-q", f"lammps[mpi]=={LAMMPS_VERSION}"],
                   check=True)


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
    """subprocess.run; returns the share of one core the child got (its CPU time, user +
    system, over its wall time: below 1 when the machine is busy) and the completed process."""
    r0, t0 = resource.getrusage(resource.RUSAGE_CHILDREN), time.perf_counter()
    done = subprocess.run(cmd, check=True, **kw)
    r1, t1 = resource.getrusage(resource.RUSAGE_CHILDREN), time.perf_counter()
    cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
    return cpu / (t1 - t0), done


def impact_velocities(pos, mass, v0):
    """Velocities exactly as sim-core's impact loading: v0 x/|x|, then minus the centre-of-mass
    velocity (same summation order)."""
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
    return vel


def write_data(path, mesh, v0, mat):
    """Atoms (bpm/sphere), one bond type per bond, the initial velocities, and the bond_coeff
    commands (in path.coeffs). Springs: diameter 0 (a point mass: `density` is the mass), k per
    bond. Beams: the diameter that gives the node's inertia (beams.py). Returns the stiffness of
    every bond (springs: k; beams: (Kr, Ks, Kt, Kb))."""
    pos, mass, bonds = mesh["positions"], mesh["masses"], mesh["bonds"]
    vel = impact_velocities(pos, mass, v0)
    if mat["model"] == "beam":
        spheres = beams.sphere_columns(mesh, mat["thickness"])
        coeffs, stiff = beams.bond_coeffs(mesh, mat["young"], mat["poisson"], mat["thickness"],
                                          mat["eps_c"], mat["theta_th"])
    else:
        spheres = [(0, m) for m in mass]
        # k = E h w / l (sim-core: young * thickness * w / l, same operation order).
        stiff = [mat["young"] * mat["thickness"] * w / l
                 for w, l in zip(mesh["dual_lengths"], mesh["rest_lengths"])]
        coeffs = [f"bond_coeff {b + 1} {k!r} {mat['eps_c']!r} 0.0" for b, k in enumerate(stiff)]
    ext = 1.5 * mat["radius"]
    out = [
        "shellfrag mesh -> LAMMPS (bench/lammps/compare.py)",
        "",
        f"{len(pos)} atoms",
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
    out += [f"{i + 1} 1 1 {d!r} {rho!r} {p[0]!r} {p[1]!r} {p[2]!r}"
            for i, ((d, rho), p) in enumerate(zip(spheres, pos))]
    out += ["", "Velocities", ""]
    out += [f"{i + 1} {v[0]!r} {v[1]!r} {v[2]!r} 0 0 0" for i, v in enumerate(vel)]
    out += ["", "Bonds", ""]
    out += [f"{b + 1} {b + 1} {i + 1} {j + 1}" for b, (i, j) in enumerate(bonds)]
    path.write_text("\n".join(out) + "\n")
    # The bpm bond styles can only be set once the box exists, so their coefficients cannot be
    # read from the data file: one bond_coeff command per bond type instead.
    path.with_suffix(".coeffs").write_text("\n".join(coeffs) + "\n")
    return stiff


def input_script(data, model, dt, warm, end, every, l_mean, energy_every=None):
    """Input script: run `warm` steps, then `end - warm` steps (warm = 0: one run). Beams with
    energy_every: a `dump local` of every live bond's type, length and force and a dump of
    the atoms' positions and orientations each energy_every steps of the second run
    (bpm/rotational tallies no energy; beams.dump_energies sums it)."""
    # No pair forces in the model; the bpm styles need a pair style, so `zero` with a cutoff far
    # below the shortest bond (poisson-disk placement: >= 0.5 sqrt(4 pi R^2 / N)). The skin is
    # half a bond length, so neighbour lists (and with them the bond list) are rebuilt only
    # every ~100 steps; bins of two bond lengths keep the bin count small on a hollow shell.
    # Atom sorting is off: the atoms keep shellfrag's Hilbert order, which is local already.
    # One rank and a non-periodic box: no ghost atoms, so the communication cutoff (set to
    # LAMMPS's bond-length estimate to silence its warning) costs nothing.
    if model == "beam":
        style = "bond_style bpm/rotational smooth no break yes"
        fix = "fix 1 all nve/bpm/sphere"
        second = "compute erot all erotate/sphere\nthermo_style custom step ke c_erot"
    else:
        style = "bond_style bpm/spring smooth no break yes"
        fix = "fix 1 all nve"
        second = "thermo_style custom step ke pe"
    dump = ""
    if model == "beam" and energy_every:
        dump = (f"compute bt all property/local btype\n"
                f"compute bl all bond/local dist b5 b6 b7\n"
                f"dump e all local {energy_every} {data}.bonds.dump c_bt c_bl[*]\n"
                f"dump_modify e format line \"%.0f %.17g %.17g %.17g %.17g\"\n"
                f"compute q all property/atom quatw quati quatj quatk\n"
                f"dump q all custom {energy_every} {data}.atoms.dump id x y z c_q[*]\n"
                f"dump_modify q sort id format float %.17g\n")
    runs = (f"run {warm}\n" if warm else "") + dump + f"run {end - warm}\n"
    return f"""units si
atom_style bpm/sphere
boundary s s s
newton on off
comm_modify vel yes cutoff {8.0 * l_mean!r}
atom_modify map array sort 0 0.0
special_bonds lj 0 1 1 coul 1 1 1
read_data {data}.data
{style}
include {data}.coeffs
pair_style zero {0.05 * l_mean!r}
pair_coeff * *
neighbor {0.5 * l_mean!r} bin
neigh_modify every 1 delay 0 check yes binsize {2.0 * l_mean!r}
timestep {dt!r}
{fix}
variable r atom sqrt(x*x+y*y+z*z)
compute rmean all reduce ave v_r
compute nb all nbond/atom
compute nbsum all reduce sum c_nb
{second} c_rmean c_nbsum
thermo_modify format float %.17g norm no lost error
thermo {every}
{runs}"""


def run(lmp, env, workdir, infile, logname, second):
    """Runs LAMMPS; returns the Loop times of its runs, the last run's step count, the thermo
    samples ({step, kinetic, `second` (the second thermo column: elastic or rotational),
    mean_radius, live}) and the run's CPU figures."""
    logf = workdir / logname
    share, _ = run_measured([str(lmp), "-in", str(infile), "-log", str(logf), "-screen", "none"],
                            env=env, cwd=workdir)
    text = logf.read_text()
    loops = re.findall(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps", text)
    if not loops:
        sys.exit(f"no Loop time in {logf}")
    if any(int(p) != 1 for _, p, _ in loops):
        sys.exit(f"LAMMPS ran on more than one proc: {loops}")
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
            second: vals[1],
            "mean_radius": vals[2],
            "live": int(round(vals[3])) // 2,
        }
    return [float(t) for t, _, _ in loops], int(loops[-1][2]), [rows[k] for k in sorted(rows)], info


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
