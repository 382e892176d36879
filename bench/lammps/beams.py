"""The beam scene of compare.py: shellfrag's beams (`"bond_model": "beam"`) as LAMMPS
`bond_style bpm/rotational` on the same network.

shellfrag (sim-core/src/bond/beam/sections.rs) makes each bond a Timoshenko beam of length l, width w
(the dual edge) and height h (the thickness). About a bending axis a with second moment I_a and
shear parameter Phi_a = 12 E I_a / (kappa G A l^2), the ends' rotations p, q against the chord
cost U = (c1 p^2 + 2 c2 p q + c1 q^2) / 2 with c1 = (4 + Phi) E I / (l (1 + Phi)) and
c2 = (2 - Phi) E I / (l (1 + Phi)). In the symmetric and antisymmetric parts s = (p + q) / 2 and
theta = p - q (the relative rotation of the two nodes), U = (c1 + c2) s^2 + (c1 - c2) theta^2 / 4.

bpm/rotational (Wang 2009; LAMMPS src/BPM/bond_bpm_rotational.cpp) has, for small angles, the
energy Ks (l s)^2 / 2 + Kb theta^2 / 2 + Kt psi^2 / 2 beside Kr (r - r0)^2 / 2: its shear
displacement is l times the chord's angle against the mean of the two nodes' rotations (in its
terms the chord's angle gamma in particle 2's frame minus half the relative rotation theta), and
Kb acts on theta. So the same quadratic form is Ks = 2 (c1 + c2) / l^2 (= 12 E I / (l^3 (1 + Phi))),
Kb = (c1 - c2) / 2 (= E I / l for any Phi) and Kt = G J / l. The difference: bpm/rotational is
isotropic about the bond (one Ks, one Kb), shellfrag's beam has two axes, the shell normal
(in-plane bending, I = h w^3 / 12) and the in-plane transverse one (out-of-plane bending,
I = w h^3 / 12). LAMMPS gets the in-plane values: under a radial load the irregular network
moves its nodes a little in the shell's plane (the strains are equal only to ~0.1 %), which
shears and bends the beams in that plane, so these are the values the physics check engages
(with the mean of the two axes, the kinetic energies differ by 4e-10 instead of 3e-12 at
N = 10^4). LAMMPS's out-of-plane bending is then (w / h)^2 times shellfrag's.

Breaking. shellfrag: (eps / eps_th)^2 + max(|phi_a|, |phi_b|) / theta_th >= 1, eps in tension only,
phi the ends' bending angles against the chord. bpm/rotational: Fr / Fcr + |Fs| / Fcs + |Tb| / Tcb +
|Tt| / Tct >= 1, with Fr signed (compression makes the other terms need more). For one bending
axis max(|p|, |q|) = |s| + |theta| / 2, so Fcs = Ks l theta_th and Tcb = 2 Kb theta_th give the
same bending term; Fcr = Kr eps_th l0 puts the stretch threshold at the same strain; shellfrag's
beams do not break in torsion (Tct: 1e300). The two rules still differ: stretch enters
squared in one and linearly in the other, and bending about two axes at once adds as vectors.
"""

import math

KAPPA = 5.0 / 6.0  # shear correction of a rectangle, as sim-core
NO_LIMIT = 1e300  # a critical force or torque that is never reached


def torsion_constant(w, h):
    """Saint-Venant's J of a w x h rectangle, the formula of sim-core's bond/beam/sections.rs."""
    a, b = max(w, h), min(w, h)
    r = b / a
    return a * b**3 * (1.0 / 3.0 - 0.21 * r * (1.0 - r**4 / 12.0))


def bending_coefficients(young, shear, i_a, area, l):
    """(c1, c2) of the end moments about an axis with second moment i_a (sim-core's formula)."""
    phi = 12.0 * young * i_a / (KAPPA * shear * area * l * l)
    k = young * i_a / (l * (1.0 + phi))
    return (4.0 + phi) * k, (2.0 - phi) * k


def node_inertia(mesh, thickness):
    """shellfrag's I_i = m_i (A_i / (4 pi) + h^2 / 12) of every node."""
    return [m * (a / (4.0 * math.pi) + thickness * thickness / 12.0)
            for m, a in zip(mesh["masses"], mesh["cell_areas"])]


def sphere_columns(mesh, thickness):
    """(diameter, density) per atom for `atom_style bpm/sphere`: the sphere's inertia
    0.4 m (d/2)^2 equals I_i, and the density gives the node's mass (LAMMPS: m = 4/3 pi r^3 rho)."""
    out = []
    for m, inertia in zip(mesh["masses"], node_inertia(mesh, thickness)):
        r = math.sqrt(inertia / (0.4 * m))
        out.append((2.0 * r, m / (4.0 * math.pi / 3.0 * r * r * r)))
    return out


def stiffnesses(young, poisson, thickness, l, w):
    """(Kr, Ks, Kt, Kb) of one bond (see the module doc): shear and bending in the shell's
    plane."""
    shear = young / (2.0 * (1.0 + poisson))
    h = thickness
    kr = young * thickness * w / l  # sim-core's k, same operation order
    c1, c2 = bending_coefficients(young, shear, h * w**3 / 12.0, w * h, l)
    return kr, 2.0 * (c1 + c2) / (l * l), shear * torsion_constant(w, h) / l, (c1 - c2) / 2.0


def bond_coeffs(mesh, young, poisson, thickness, eps_c, theta_th):
    """One `bond_coeff` line per bond type (one type per bond): Kr Ks Kt Kb, the critical
    Fr Fs Tt Tb, and the four damping factors (0); and the (Kr, Ks, Kt, Kb) of every bond."""
    lines, stiff = [], []
    for b, (l, w) in enumerate(zip(mesh["rest_lengths"], mesh["dual_lengths"])):
        kr, ks, kt, kb = stiffnesses(young, poisson, thickness, l, w)
        crit = (kr * eps_c * l, ks * l * theta_th, NO_LIMIT, 2.0 * kb * theta_th)
        vals = (kr, ks, kt, kb) + crit + (0.0, 0.0, 0.0, 0.0)
        lines.append(f"bond_coeff {b + 1} " + " ".join(repr(v) for v in vals))
        stiff.append((kr, ks, kt, kb))
    return lines, stiff


def axis_ratio(mesh, thickness):
    """(min, median, max) over the bonds of (w / h)^2, LAMMPS's out-of-plane bending stiffness
    over shellfrag's (exact for slender beams)."""
    r = sorted((w / thickness) ** 2 for w in mesh["dual_lengths"])
    return r[0], r[len(r) // 2], r[-1]


def rest_lengths_as_lammps(mesh):
    """r0 of every bond as bpm/rotational computes it at setup (sqrt of the squared difference
    of the positions read from the data file, lower atom ID first)."""
    pos = mesh["positions"]
    out = []
    for i, j in mesh["bonds"]:
        a, b = (i, j) if i < j else (j, i)
        d = [pos[a][k] - pos[b][k] for k in range(3)]
        out.append(math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]))
    return out


def read_dump(path):
    """{step: [the entry lines, split]} of a LAMMPS dump (local or custom)."""
    out = {}
    with open(path) as f:
        lines = iter(f)
        for line in lines:
            if line.startswith("ITEM: TIMESTEP"):
                step = int(next(lines))
            elif line.startswith("ITEM: NUMBER OF"):
                count = int(next(lines))
            elif line.startswith("ITEM: ENTRIES") or line.startswith("ITEM: ATOMS"):
                out[step] = [next(lines).split() for _ in range(count)]
    return out


def rotation_vector(q):
    """The rotation vector (angle times axis) of the unit quaternion (w, x, y, z)."""
    w, v = q[0], q[1:]
    n = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    if n == 0.0:
        return (0.0, 0.0, 0.0)
    a = 2.0 * math.atan2(n, w) / n
    return (a * v[0], a * v[1], a * v[2])


def dump_energies(bond_dump, atom_dump, bonds, stiff, r0):
    """{step: elastic energy} of bpm/rotational's small-angle form (module doc), which LAMMPS
    does not tally itself: from a `dump local` of every live bond's type, length and force on
    its first atom (compute bond/local dist b5 b6 b7) the stretching energy Fr^2 / (2 Kr),
    Fr = Kr (r - r0), and the shear energy |Fs|^2 / (2 Ks), Fs the force across the bond
    (|F|^2 - Fr^2); from a dump of the atoms' positions and orientations the bending and twist
    energy Kb theta^2 / 2 + Kt psi^2 / 2 of the nodes' relative rotation, split across and
    along the bond (to first order in the angles, which stay below 1e-6 here)."""
    atoms = read_dump(atom_dump)
    out = {}
    for step, entries in read_dump(bond_dump).items():
        by_id = {int(a[0]): [float(x) for x in a[1:]] for a in atoms[step]}
        total = 0.0
        for t, d, fx, fy, fz in entries:
            b = int(t) - 1
            kr, ks, kt, kb = stiff[b]
            fr = kr * (float(d) - r0[b])
            cross = float(fx) ** 2 + float(fy) ** 2 + float(fz) ** 2 - fr * fr
            i, j = bonds[b]
            xi, xj = by_id[i + 1], by_id[j + 1]
            e = [xi[k] - xj[k] for k in range(3)]
            n = math.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2])
            wi, wj = rotation_vector(xi[3:]), rotation_vector(xj[3:])
            rel = [wi[k] - wj[k] for k in range(3)]
            along = (rel[0] * e[0] + rel[1] * e[1] + rel[2] * e[2]) / n
            across = rel[0] ** 2 + rel[1] ** 2 + rel[2] ** 2 - along * along
            total += 0.5 * (fr * fr / kr + cross / ks + kb * across + kt * along * along)
        out[step] = total
    return out
