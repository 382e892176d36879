"""Export tests: run `shellfrag run --export`, read the files back with the reference readers
(VTK's vtkXMLPolyDataReader for the .vtp frames, ASE for the extended XYZ file, the .pvd as
XML) and compare them with the run's own outputs (fragments.json, summary.json) and with the
tessellation of `shellfrag mesh` for the same nodes and seed.

Environment (set by run.sh): SHELLFRAG_BIN, WORK (a scratch directory). Prints one line per
check and a final `N passed, N failed`.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import ase.io
import numpy as np
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkIOXML import vtkXMLPolyDataReader

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from checks import check, exit_code  # noqa: E402 - tests/checks.py, shared by the suites

BIN = os.environ["SHELLFRAG_BIN"]
WORK = Path(os.environ["WORK"])
NODES, SEED, INTERVAL = 3000, 3, 1.0  # R/c between frames


def run(args: list[str]) -> subprocess.CompletedProcess:
    return subprocess.run([BIN, *args], capture_output=True, text=True, timeout=600)


class Frame:
    """One .vtp file as VTK reads it."""

    def __init__(self, path: Path) -> None:
        reader = vtkXMLPolyDataReader()
        reader.SetFileName(str(path))
        reader.Update()
        assert reader.GetErrorCode() == 0, f"{path}: VTK error {reader.GetErrorCode()}"
        pd = reader.GetOutput()
        self.n_points = pd.GetNumberOfPoints()
        self.positions = vtk_to_numpy(pd.GetPoints().GetData())
        point = pd.GetPointData()
        self.velocity = vtk_to_numpy(point.GetArray("velocity"))
        self.fragment = vtk_to_numpy(point.GetArray("fragment"))
        self.mass = vtk_to_numpy(point.GetArray("mass"))
        self.n_verts = pd.GetNumberOfVerts()
        lines = pd.GetLines()
        self.n_lines = pd.GetNumberOfLines()
        self.line_points = vtk_to_numpy(lines.GetConnectivityArray()).reshape(-1, 2)
        offsets = vtk_to_numpy(lines.GetOffsetsArray())
        assert np.all(np.diff(offsets) == 2), "every line cell has two points"
        self.bond = vtk_to_numpy(pd.GetCellData().GetArray("bond"))
        self.time = pd.GetFieldData().GetArray("TimeValue").GetValue(0)


def main() -> int:
    out, export = WORK / "out", WORK / "export"
    cfg = WORK / "c.json"
    # The paper's springs (configs/springs.json), whose thickness `shellfrag mesh`'s default
    # areal density assumes, shattered at E0/E* = 1.2.
    springs = json.loads((Path(__file__).resolve().parents[2] / "configs" / "springs.json").read_text())
    springs.update({"nodes": NODES, "seed": SEED, "max_time": 8,
                    "loading": {"kind": "impact", "energy_ratio": 1.2}})
    cfg.write_text(json.dumps(springs))
    p = run(["run", "--config", str(cfg), "--out", str(out), "--quiet",
             "--export", str(export), "--export-interval", str(INTERVAL)])
    if p.returncode != 0:
        print(f"FAIL shellfrag run --export: {p.returncode}: {p.stderr}")
        print("0 passed, 1 failed")
        return 1
    p = run(["mesh", "--nodes", str(NODES), "--seed", str(SEED), "--out", str(WORK / "mesh.json")])
    assert p.returncode == 0, p.stderr
    mesh = json.loads((WORK / "mesh.json").read_text())
    summary = json.loads((out / "summary.json").read_text())
    fragments = json.loads((out / "fragments.json").read_text())
    transit = summary["natural_units"]["transit_time"]

    collection = ET.parse(export / "shell.pvd").getroot()
    datasets = collection.findall("./Collection/DataSet")
    times = np.array([float(d.get("timestep")) for d in datasets])
    frames = [Frame(export / d.get("file")) for d in datasets]
    xyz = ase.io.read(export / "shell.xyz", index=":", format="extxyz")

    def pvd_times():
        # Every INTERVAL from 0, then the final state (the step after the last stop check).
        regular = times[:-1]
        assert regular[0] == 0.0
        np.testing.assert_allclose(np.diff(regular), INTERVAL, rtol=0, atol=2 * summary["dt"] / transit)
        last = (summary["sim_time"] - summary["dt"]) / transit
        assert abs(times[-1] - last) < 1e-9 * last, (times[-1], last)
        # The last regular frame is the last one due before the final state.
        assert regular[-1] < times[-1] <= regular[-1] + INTERVAL + summary["dt"] / transit
        assert [f.time for f in frames] == list(times), "TimeValue of each .vtp"

    def node_counts():
        for f in frames:
            assert f.n_points == NODES and f.n_verts == NODES
            assert len(f.velocity) == len(f.fragment) == len(f.mass) == NODES
            assert len(f.bond) == NODES + f.n_lines and np.all(f.bond[:NODES] == -1)
        assert len(xyz) == len(frames) and all(len(a) == NODES for a in xyz)

    def first_frame_is_the_mesh():
        f = frames[0]
        np.testing.assert_array_equal(f.positions, np.array(mesh["positions"]))
        np.testing.assert_allclose(f.mass, mesh["masses"], rtol=1e-12)
        assert f.n_lines == 0 and np.all(f.fragment == 0)

    def last_frame_is_fragments_json():
        f = frames[-1]
        np.testing.assert_array_equal(f.fragment, fragments["fragment_ids"])
        for g in fragments["fragments"]:
            nodes = np.array(g["node_indices"])
            m = f.mass[nodes]
            assert abs(m.sum() - g["mass"]) <= 1e-12 * g["mass"]
            centre = (m[:, None] * f.positions[nodes]).sum(axis=0) / m.sum()
            velocity = (m[:, None] * f.velocity[nodes]).sum(axis=0) / m.sum()
            np.testing.assert_allclose(centre, g["centre"], rtol=0, atol=1e-12)
            speed = np.abs(f.velocity).max()
            np.testing.assert_allclose(velocity, g["velocity"], rtol=0, atol=1e-12 * speed)

    def broken_bonds_are_line_cells():
        bonds = np.array(mesh["bonds"])
        for f in frames:
            b = f.bond[NODES:]
            np.testing.assert_array_equal(f.line_points, bonds[b])
        last = frames[-1].bond[NODES:]
        assert list(last) == fragments["broken_bonds"], "in breaking order"
        assert len(last) == summary["broken_bonds"] > 0
        counts = [f.n_lines for f in frames]
        assert counts == sorted(counts), "cracks only grow"

    def xyz_equals_vtp():
        for a, f, t in zip(xyz, frames, times):
            np.testing.assert_array_equal(a.get_positions(), f.positions)
            np.testing.assert_array_equal(a.arrays["velo"], f.velocity)
            np.testing.assert_array_equal(a.arrays["mass"], f.mass)
            np.testing.assert_array_equal(a.arrays["fragment"], f.fragment)
            assert a.info["Time"] == t, (a.info["Time"], t)
            assert not a.pbc.any()

    def bad_input_names_the_option():
        for args, option in [
            (["--export-interval", "0"], "--export-interval"),
            (["--export-interval", "-1"], "--export-interval"),
            (["--export", str(cfg / "sub")], "--export"),
        ]:
            cmd = ["run", "--config", str(cfg), "--out", str(WORK / "bad"), "-q"]
            if args[0] != "--export":
                cmd += ["--export", str(WORK / "bad-export")]
            p = run(cmd + args)
            assert p.returncode == 2, (args, p.returncode, p.stderr)
            named = p.stderr.startswith(f"error: {option}") and p.stderr[7 + len(option)] in ": "
            assert named and p.stderr.count("\n") == 1, (args, p.stderr)

    check("pvd times: every interval from 0, then the final state", pvd_times)
    check("node counts of every frame (vtk and ase)", node_counts)
    check("first frame: the mesh's positions and masses", first_frame_is_the_mesh)
    check("last frame: fragment ids, masses, centres and velocities of fragments.json",
          last_frame_is_fragments_json)
    check("broken bonds as line cells between the bond's nodes", broken_bonds_are_line_cells)
    check("extended XYZ (ase) equals the .vtp frames (vtk)", xyz_equals_vtp)
    check("bad --export / --export-interval: exit 2 naming the option", bad_input_names_the_option)
    return exit_code()


if __name__ == "__main__":
    sys.exit(main())
