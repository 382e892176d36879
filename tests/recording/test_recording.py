"""Recording tests: run `shellfrag run --rrd`, verify the file with `rerun rrd verify`, read it
back with `rerun.experimental.RrdReader` and compare it with the run's own outputs.

Environment (set by run.sh): SHELLFRAG_BIN, RERUN (the `rerun` CLI of the venv), WORK (a
scratch directory). Prints one line per check and a final `N passed, N failed`.
"""

from __future__ import annotations

import csv
import json
import math
import os
import shutil
import subprocess
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np
import pyarrow as pa
import rerun.experimental as rx

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from checks import check, exit_code, results  # noqa: E402 - tests/checks.py, shared by the suites

BIN = os.environ["SHELLFRAG_BIN"]
RERUN = os.environ["RERUN"]
WORK = Path(os.environ["WORK"])
PALETTE = 24  # server/palette/src/lib.rs: FRAGMENT_COLOURS.len()


def class_of(fragment: int, largest: int) -> int:
    """1 + shellfrag_palette::colour_index (the multiply-xorshift hash), 0 for the largest."""
    if fragment == largest:
        return 0
    h = (fragment * 2654435761) & 0xFFFFFFFF
    h ^= h >> 15
    h = (h * 2246822519) & 0xFFFFFFFF
    h ^= h >> 13
    return 1 + h % PALETTE


class Run:
    """One `shellfrag run --rrd` and its outputs."""

    def __init__(self, name: str, sets: list[str]) -> None:
        self.dir = WORK / name
        self.dir.mkdir(parents=True, exist_ok=True)
        self.rrd = self.dir / "run.rrd"
        state = self.dir / "final_state.json"
        cmd = [BIN, "run", "--quiet", "--out", str(self.dir), "--rrd", str(self.rrd)]
        for s in sets:
            cmd += ["--set", s]
        env = dict(os.environ, SHELLFRAG_RECORD_FINAL_STATE=str(state))
        p = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=600)
        if p.returncode != 0:
            raise RuntimeError(f"{cmd} failed ({p.returncode}): {p.stderr}")
        self.summary = json.loads((self.dir / "summary.json").read_text())
        self.final = json.loads(state.read_text())
        with open(self.dir / "series.csv") as f:
            reader = csv.DictReader(f)
            self.series = list(reader)
            columns = list(reader.fieldnames or [])
        # The simulation's scalars, in the order of its table: between t and residual.
        self.scalar_names = columns[1 : columns.index("residual")]
        self.load()

    def load(self) -> None:
        reader = rx.RrdReader(self.rrd)
        self.recordings = reader.recordings()
        self.blueprints = reader.blueprints()
        # entity -> component -> list of (step, sim_time_ns, value) rows; static: step None.
        self.data: dict[str, dict[str, list]] = defaultdict(lambda: defaultdict(list))
        self.timelines: dict[str, set[str]] = defaultdict(set)
        for chunk in reader.stream():
            rb: pa.RecordBatch = chunk.to_record_batch()
            names = rb.schema.names
            static = chunk.is_static
            steps = rb.column("step").to_pylist() if "step" in names else [None] * rb.num_rows
            times = (
                rb.column("sim_time").cast(pa.int64()).to_pylist()
                if "sim_time" in names
                else [None] * rb.num_rows
            )
            if not static:
                self.timelines[chunk.entity_path].update(chunk.timeline_names)
            for name in names:
                if name in ("rerun.controls.RowId", "log_time", "step", "sim_time"):
                    continue
                col = rb.column(name)
                for i in range(rb.num_rows):
                    if col[i].is_valid:
                        self.data[chunk.entity_path][name].append((steps[i], times[i], col[i]))
        for comps in self.data.values():
            for rows in comps.values():
                rows.sort(key=lambda r: (-1 if r[0] is None else r[0]))

    def rows(self, entity: str, component: str) -> list:
        return self.data.get(entity, {}).get(component, [])

    def plot(self, name: str) -> str:
        """The entity of scalar `name`: /plots/{group}/{name}, for whatever group it is in."""
        found = [e for e in self.data if e.startswith("/plots/") and e.rsplit("/", 1)[1] == name]
        assert len(found) == 1, f"scalar {name}: entities {found}"
        return found[0]

    def last(self, entity: str, component: str):
        rows = self.rows(entity, component)
        assert rows, f"{entity}:{component} missing"
        return rows[-1]


def vec3(value) -> np.ndarray:
    """A list<fixed_size_list<f32, 3>> cell as an (n, 3) float32 array."""
    return np.asarray(value.values.flatten().to_numpy(zero_copy_only=False), dtype=np.float32).reshape(-1, 3)


def flat(value) -> np.ndarray:
    return np.asarray(value.values.to_numpy(zero_copy_only=False))


def checks_for(label: str, run: Run) -> None:
    n = run.summary["n_nodes"]
    final = run.final

    def verify():
        p = subprocess.run([RERUN, "rrd", "verify", str(run.rrd)], capture_output=True, text=True)
        assert p.returncode == 0, p.stdout + p.stderr

    check(f"{label}: rerun rrd verify", verify)

    def stores():
        assert len(run.recordings) == 1, run.recordings
        assert run.recordings[0].application_id == "shellfrag"
        assert len(run.blueprints) == 1, "no blueprint store"

    check(f"{label}: one recording and one blueprint", stores)

    def entities():
        want = {
            "/shell": [
                "Points3D:positions",
                "Points3D:class_ids",
                "Points3D:radii",
                "Mesh3D:triangle_indices",
                "Mesh3D:vertex_colors",
                "AnnotationContext:context",
                "fragment_id",
            ],
        }
        # One plot per scalar of series.csv (the simulation's table), and no other.
        assert {"kinetic", "broken_bonds", "n_fragments"} <= set(run.scalar_names), run.scalar_names
        plots = {run.plot(name) for name in run.scalar_names} | set(CRACK_PLOTS)
        assert plots == {e for e in run.data if e.startswith("/plots/")}, plots
        for e in plots:
            want[e] = ["Scalars:scalars", "SeriesLines:names"]
        for entity, comps in want.items():
            for c in comps:
                assert run.rows(entity, c), f"{entity}:{c} missing"
        cracks = [e for e in run.data if e.startswith("/cracks/")]
        assert cracks, "no crack entities"
        for e in cracks:
            assert run.rows(e, "LineStrips3D:strips"), e

    check(f"{label}: entities and components", entities)

    def timelines():
        assert run.timelines, "no temporal data"
        for entity, tl in run.timelines.items():
            if entity == "/__properties":
                continue
            assert {"step", "sim_time"} <= tl, f"{entity}: timelines {tl}"

    check(f"{label}: timelines step and sim_time", timelines)

    def statics():
        for c in ["Mesh3D:triangle_indices", "AnnotationContext:context", "Points3D:radii"]:
            rows = run.rows("/shell", c)
            assert len(rows) == 1 and rows[0][0] is None, f"{c}: {len(rows)} rows, static={rows[0][0] is None}"
        tris = vec3_u32(run.rows("/shell", "Mesh3D:triangle_indices")[0][2])
        assert tris.shape == (run.summary["n_triangles"], 3), tris.shape
        assert tris.max() == n - 1 and tris.min() == 0
        ctx = run.rows("/shell", "AnnotationContext:context")[0][2]
        entries = ctx.as_py()[0]
        assert len(entries) == PALETTE + 1, len(entries)
        first = entries[0]["class_description"]["info"]
        assert entries[0]["class_id"] == 0 and first["label"] == "largest fragment", first
        ids = [e["class_id"] for e in entries]
        assert ids == list(range(PALETTE + 1))

    check(f"{label}: static mesh topology, annotation context, radii", statics)

    def one_row_per_frame():
        pos = run.rows("/shell", "Points3D:positions")
        steps = [r[0] for r in pos]
        assert len(pos) == final["frames"], f"{len(pos)} rows, {final['frames']} frames"
        assert steps == final["recorded_steps"], "recorded steps differ"
        assert steps == sorted(set(steps)), "steps not unique and increasing"
        assert steps[0] == 0 and steps[-1] == final["step"], (steps[0], steps[-1], final["step"])
        assert final["step"] <= run.summary["steps"]
        for _, _, v in pos:
            assert vec3(v).shape == (n, 3)
        times = [r[1] for r in pos]
        assert times == sorted(times)

    check(f"{label}: one positions row per recorded frame", one_row_per_frame)

    def frame_interval():
        # Frame k (all but the final one) is the first step at or after k * record_interval;
        # default record_interval: 1/10 of the breathing period.
        cfg = run.summary["config"]
        units = run.summary["natural_units"]
        interval = (
            cfg["record_interval"] * units["transit_time"]
            if cfg.get("record_interval") is not None
            else units["breathing_period"] / 10
        )
        dt = run.summary["dt"]
        times = [r[1] * 1e-9 for r in run.rows("/shell", "Points3D:positions")][:-1]
        assert len(times) >= 3, len(times)
        for k, t in enumerate(times):
            assert k * interval - 1e-8 <= t < k * interval + dt + 1e-8, (k, t, k * interval, dt)

    check(f"{label}: frame rate set in sim time", frame_interval)

    def last_positions():
        _, _, v = run.last("/shell", "Points3D:positions")
        got = vec3(v)
        want = np.asarray(final["positions"], dtype=np.float32)
        assert np.array_equal(got, want), f"max diff {np.abs(got - want).max()}"
        # Every recorded frame at a step the simulation also sampled has the series' mean radius.
        series = {int(r["step"]): float(r["mean_radius"]) for r in run.series}
        matched = 0
        for step, _, v in run.rows("/shell", "Points3D:positions"):
            if step in series:
                mean_r = float(np.linalg.norm(vec3(v).astype(np.float64), axis=1).mean())
                assert abs(mean_r - series[step]) < 1e-6 * series[step], (step, mean_r, series[step])
                matched += 1
        assert matched >= 3, f"only {matched} recorded frames at series steps"

    check(f"{label}: last positions equal the final state", last_positions)

    def last_classes():
        ids = np.asarray(final["fragment_ids"], dtype=np.int64)
        assert ids.shape == (n,)
        assert len(np.unique(ids)) == run.summary["n_fragments"], "fragment count differs from summary"
        # Fragment id = smallest node index of the fragment.
        first = {}
        for i, f in enumerate(ids):
            first.setdefault(int(f), i)
        assert all(k == v for k, v in first.items()), "fragment id is not the smallest node index"
        _, _, fv = run.last("/shell", "fragment_id")
        got_ids = np.asarray(fv.values.to_numpy(zero_copy_only=False)) if hasattr(fv, "values") else None
        if got_ids is None:
            got_ids = np.asarray(fv.as_py())
        assert np.array_equal(got_ids.astype(np.int64), ids), "fragment_id differs"
        largest = final["largest_fragment"]
        want = np.array([class_of(int(f), largest) for f in ids], dtype=np.int64)
        _, _, cv = run.last("/shell", "Points3D:class_ids")
        got = flat(cv).astype(np.int64)
        assert np.array_equal(got, want), "class ids differ"
        assert np.array_equal(got, np.asarray(final["class_ids"])), "class ids differ from final_state"
        # The largest fragment holds the largest share of nodes among the big ones.
        share = float((ids == largest).sum()) / n
        assert abs(share - run.summary["m_max_over_m_tot"]) < 0.05 + 0.5 * run.summary["m_max_over_m_tot"], share

    check(f"{label}: last class ids and fragment ids equal the final state", last_classes)

    def only_changes():
        for c in ["Points3D:class_ids", "Mesh3D:vertex_colors", "fragment_id"]:
            rows = run.rows("/shell", c)
            assert 1 <= len(rows) <= final["frames"], (c, len(rows))
            prev = None
            for _, _, v in rows:
                cur = v.as_py()
                assert cur != prev, f"{c}: unchanged value re-logged"
                prev = cur
        cls = run.rows("/shell", "Points3D:class_ids")
        col = run.rows("/shell", "Mesh3D:vertex_colors")
        assert [r[0] for r in cls] == [r[0] for r in col]

    check(f"{label}: fragment labels logged only when they change", only_changes)

    def cracks():
        entities = sorted(e for e in run.data if e.startswith("/cracks/"))
        total = 0
        by_step = {}
        radius = run.summary["config"]["radius"]
        for e in entities:
            rows = run.rows(e, "LineStrips3D:strips")
            assert len(rows) == 1, f"{e}: {len(rows)} rows"
            step, _, v = rows[0]
            strips = v.as_py()
            assert all(len(s) == 2 for s in strips)
            pts = np.asarray([p for s in strips for p in s], dtype=np.float64)
            r = np.linalg.norm(pts, axis=1)
            assert np.allclose(r, radius, rtol=1e-5), "crack points not on the reference sphere"
            total += len(strips)
            by_step[step] = len(strips)
        assert total == run.summary["broken_bonds"] == final["broken_bonds"], (
            total,
            run.summary["broken_bonds"],
        )
        # Growth: at each recorded frame the cracks so far = the broken-bond count then.
        recorded = run.rows("/shell", "Points3D:positions")
        bb = {r[0]: r[2].as_py() for r in run.rows(run.plot("broken_bonds"), "Scalars:scalars")}
        cum = 0
        for step, _, _ in recorded:
            cum += by_step.get(step, 0)
            assert step in bb, f"no broken_bonds scalar at recorded step {step}"
            assert bb[step] == [float(cum)], (step, bb[step], cum)
        assert set(by_step) <= {r[0] for r in recorded}
        if total > 0:
            assert len(entities) >= 2 or total < 50, "cracks should appear over several frames"

    check(f"{label}: cracks logged once when they appear, along dual edges", cracks)

    def scalars():
        series = {int(r["step"]): r for r in run.series}
        matched = 0
        # A dimensionless run's energies are in E*.
        cfg = run.summary["config"]
        dimensionless = cfg["radius"] == 1 and cfg["young"] == 1 and cfg["density"] == 1
        e_star_scale = 1.0 / run.summary["natural_units"]["e_star"] if dimensionless else 1.0
        for e in run.scalar_names:
            rows = run.rows(run.plot(e), "Scalars:scalars")
            assert len(rows) >= final["frames"], (e, len(rows))
            scale = e_star_scale if run.plot(e).startswith("/plots/energy/") else 1.0
            for step, _, v in rows:
                if step in series and step != final["step"]:
                    want = float(series[step][e]) * scale
                    assert v.as_py() == [want], (e, step, v.as_py(), want)
                    matched += 1
        assert matched >= 5 * len(run.scalar_names), f"only {matched} samples matched series.csv"
        last = run.last(run.plot("n_fragments"), "Scalars:scalars")
        assert last[0] == final["step"] and last[2].as_py() == [float(run.summary["n_fragments"])]
        m = run.last(run.plot("m_max_over_m_tot"), "Scalars:scalars")[2].as_py()[0]
        assert abs(m - run.summary["m_max_over_m_tot"]) < 1e-12

    check(f"{label}: scalars equal series.csv and the summary", scalars)

    def blueprint():
        reader = rx.RrdReader(run.rrd)
        text = []
        for chunk in reader.stream(store=reader.blueprints()[0]):
            rb = chunk.to_record_batch()
            for name in rb.schema.names:
                if not pa.types.is_timestamp(rb.schema.field(name).type):
                    text.append(name + "=" + str(rb.column(name).to_pylist()))
        blob = "\n".join(text)
        unit = "E*" if run.summary["config"]["radius"] == 1 else "J"
        for needle in ["3D", "TimeSeries", "TextLog", "Mesh3D:vertex_positions", "Points3D:positions", "sim_time",
                       f"Energy ({unit})", "/events/nucleations/**"]:
            assert needle in blob, f"{needle!r} not in the blueprint"

    check(f"{label}: blueprint with 3D views, plots and the mesh mapping", blueprint)


CRACK_PLOTS = ["/plots/cracks/count", "/plots/cracks/length"]


def story_checks(label: str, run: Run) -> None:
    """The crack events of events.json in the recording: a log line per nucleation, merger and
    separation at its step, the nucleations' and mergers' points on the reference sphere at the
    first recorded frame that shows their break, and the crack count and length as plots."""
    events = json.loads((run.dir / "events.json").read_text())
    radius = run.summary["config"]["radius"]
    recorded = [r[0] for r in run.rows("/shell", "Points3D:positions")]

    def log():
        rows = run.rows("/events/log", "TextLog:text")
        told = [e for e in events["events"] if e["kind"] != "growth"]
        assert len(rows) == len(told), (len(rows), len(told))
        assert sorted(r[0] for r in rows) == sorted(e["step"] for e in told)
        merges = [r[2].as_py()[0] for r in rows if "merges" in r[2].as_py()[0]]
        assert len(merges) == events["counts"]["mergers"], merges[:3]

    check(f"{label}: an event log line per nucleation, merger and separation", log)

    def points():
        for kind, key in [("nucleation", "nucleations"), ("merger", "mergers")]:
            want = [e for e in events["events"] if e["kind"] == kind]
            got = []
            for entity in (e for e in run.data if e.startswith(f"/events/{key}/")):
                rows = run.rows(entity, "Points3D:positions")
                assert len(rows) == 1, entity
                step, _, v = rows[0]
                assert step in recorded, (entity, step)
                got += [(step, tuple(p)) for p in vec3(v)]
            assert len(got) == len(want) == events["counts"][key], (kind, len(got), len(want))
            # Each at the first recorded frame at or after its break, where it was.
            first_seen = [(next(s for s in recorded if s >= e["step"]), e["position"]) for e in want]
            assert sorted(s for s, _ in got) == sorted(s for s, _ in first_seen), kind
            pts = np.asarray([p for _, p in got], dtype=np.float64)
            if len(pts):
                assert np.allclose(np.linalg.norm(pts, axis=1), radius, rtol=1e-5), "off the sphere"
                want_pts = np.asarray(sorted(tuple(np.float32(x) for x in p) for _, p in first_seen))
                assert np.allclose(np.asarray(sorted(map(tuple, pts))), want_pts, atol=1e-6)

    check(f"{label}: nucleations and mergers as points where and when they happen", points)

    def plots():
        count = run.rows(CRACK_PLOTS[0], "Scalars:scalars")
        length = run.rows(CRACK_PLOTS[1], "Scalars:scalars")
        assert len(count) == len(length) == run.summary["broken_bonds"], (len(count), run.summary["broken_bonds"])
        assert count[-1][2].as_py() == [float(run.summary["cracks"]["clusters"])], count[-1][2]
        open_cracks = [c for c in events["cracks"] if c["merged_into"] is None]
        total = sum(c["length"][-1] for c in open_cracks) / radius
        assert abs(length[-1][2].as_py()[0] - total) < 1e-9 * max(total, 1), (length[-1][2], total)

    check(f"{label}: crack count and total length plots", plots)


def vec3_u32(value) -> np.ndarray:
    return np.asarray(value.values.flatten().to_numpy(zero_copy_only=False), dtype=np.int64).reshape(-1, 3)


def viewer_smoke(rrd: Path) -> None:
    """Opens the recording in the real viewer (under Xvfb, software Vulkan) and takes a
    screenshot; skipped when xvfb-run or a Vulkan driver is missing (e.g. apt-get install xvfb
    mesa-vulkan-drivers), or with SHELLFRAG_VIEWER_TEST=0."""
    icds = list(Path("/usr/share/vulkan/icd.d").glob("*.json"))
    if os.environ.get("SHELLFRAG_VIEWER_TEST") == "0" or not shutil.which("xvfb-run") or not icds:
        print("SKIP viewer screenshot (needs xvfb-run and a Vulkan driver)")
        return
    if not rrd.exists():
        return

    def screenshot():
        png = WORK / "viewer.png"
        env = dict(os.environ, WGPU_BACKEND="vulkan", RERUN_ANALYTICS="off")
        p = subprocess.run(
            ["xvfb-run", "-a", "-s", "-screen 0 1280x720x24", RERUN, "--window-size", "1280x720",
             "--screenshot-to", str(png), str(rrd)],
            env=env, capture_output=True, text=True, timeout=300,
        )
        out = p.stdout + p.stderr
        # (0.36.3 may panic while quitting after the screenshot; only the screenshot matters.)
        assert "Screenshot saved" in out, out[-3000:]
        assert png.exists() and png.stat().st_size > 20_000, out[-3000:]
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"

    check("the viewer opens the recording (screenshot)", screenshot)


def plate_checks(others: list) -> None:
    """A plate throw logs its plate once, as a static quad 0.01 R (the default gap) below the
    lowest node of the first frame; an impact run has no plate."""
    label = "plate"
    try:
        run = Run(label, ["nodes=1500", "loading.kind=plate", "loading.energy_ratio=2.0", "max_time=3"])
    except Exception as e:  # noqa: BLE001
        results.append((f"{label}: run", False, str(e)))
        print(f"FAIL {label}: run: {e}", flush=True)
        return

    def plate():
        rows = run.rows("/shell/plate", "Mesh3D:vertex_positions")
        assert len(rows) == 1 and rows[0][0] is None, f"{len(rows)} rows, want one static"
        quad = vec3(rows[0][2])
        assert quad.shape == (4, 3), quad.shape
        first = vec3(min(run.rows("/shell", "Points3D:positions"), key=lambda r: r[0])[2])
        want = first[:, 2].min() - 0.01 * run.summary["config"]["radius"]
        assert np.allclose(quad[:, 2], want, atol=1e-5), (quad[:, 2], want)
        assert run.rows("/shell/plate", "Mesh3D:triangle_indices"), "no triangles"
        for other in others:
            assert not other.rows("/shell/plate", "Mesh3D:vertex_positions"), "a plate without a plate throw"

    check(f"{label}: the plate is a static quad below the shell", plate)


def main() -> int:
    runs = [
        ("impact", ["nodes=3000", "seed=2", "loading.energy_ratio=1.0", "max_time=12"]),
        (
            "pressure",
            [
                "nodes=2000",
                "loading.pressure_ratio=1.3",
                "max_time=8",
                "record_interval=0.25",
                # Every recorded frame falls on a series sample (the mean-radius check).
                "sample_interval=0.125",
            ],
        ),
    ]
    done = []
    for label, sets in runs:
        try:
            run = Run(label, sets)
        except Exception as e:  # noqa: BLE001
            results.append((f"{label}: run", False, str(e)))
            print(f"FAIL {label}: run: {e}", flush=True)
            continue
        results.append((f"{label}: run", True, ""))
        print(f"PASS {label}: run ({run.summary['n_nodes']} nodes, {run.final['frames']} frames, "
              f"{run.summary['broken_bonds']} broken, {run.summary['n_fragments']} fragments, "
              f"{run.rrd.stat().st_size / 1e6:.2f} MB)", flush=True)
        checks_for(label, run)
        story_checks(label, run)
        done.append(run)

    plate_checks(done)
    viewer_smoke(WORK / "impact" / "run.rrd")

    def bad_path():
        p = subprocess.run(
            [BIN, "run", "--quiet", "--set", "nodes=200", "--out", str(WORK / "bad"), "--rrd",
             str(WORK / "no-such-dir" / "x.rrd")],
            capture_output=True, text=True,
        )
        assert p.returncode == 2, (p.returncode, p.stderr)
        assert "--rrd" in p.stderr and "panicked" not in p.stderr, p.stderr

    check("unwritable --rrd path: exit 2 with a message", bad_path)

    return exit_code()


if __name__ == "__main__":
    sys.exit(main())
