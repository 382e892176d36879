//! The `shellfrag run` and `shellfrag mesh` command lines: outputs and bad-input handling.

use std::path::PathBuf;
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_shellfrag"))
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("shellfrag-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `shellfrag run --config cfg --set seed=3 --out out -q` plus `extra`.
fn run_seed3(
    cfg: &std::path::Path,
    out: &std::path::Path,
    extra: &[&str],
) -> std::process::ExitStatus {
    bin()
        .args(["run", "--config", cfg.to_str().unwrap(), "--set", "seed=3"])
        .args(["--out", out.to_str().unwrap(), "-q"])
        .args(extra)
        .status()
        .unwrap()
}

/// A directory `name` with c.json: an impact at E0/E* = 1.2 on `nodes` nodes to `max_time`.
fn impact_config(name: &str, nodes: u32, max_time: f64) -> (PathBuf, PathBuf) {
    let dir = temp_dir(name);
    let cfg = dir.join("c.json");
    let text = format!(
        r#"{{"nodes": {nodes}, "loading": {{"kind": "impact", "energy_ratio": 1.2}}, "max_time": {max_time}}}"#
    );
    std::fs::write(&cfg, text).unwrap();
    (dir, cfg)
}

#[test]
fn run_writes_summary_and_series() {
    let (dir, cfg) = impact_config("run", 3000, 8.0);
    let out = dir.join("out");
    let picture = dir.join("picture.svg");
    let st = run_seed3(&cfg, &out, &["--figure3", picture.to_str().unwrap()]);
    assert!(st.success());
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    // The Figure 3 picture: in --out and where --figure3 says, one cell per node, captioned
    // with the run's crack diagnostics.
    let svg = std::fs::read_to_string(out.join("figure3.svg")).unwrap();
    assert_eq!(std::fs::read_to_string(&picture).unwrap(), svg);
    assert_eq!(svg.matches("<polygon").count(), 3000);
    let broken = s["cracks"]["broken_fraction"].as_f64().unwrap();
    assert!(
        svg.contains(&format!("broken {broken:.3}")),
        "caption of {broken}"
    );
    for key in [
        "config",
        "n_nodes",
        "n_bonds",
        "steps",
        "sim_time",
        "wall_s",
        "stop_reason",
        "n_fragments",
        "m_max_over_m_tot",
        "mbar",
        "fragment_masses",
        "energy",
        "natural_units",
    ] {
        assert!(s.get(key).is_some(), "summary lacks {key}");
    }
    assert_eq!(s["config"]["seed"], 3);
    assert_eq!(s["n_nodes"], 3000);
    let masses = s["fragment_masses"].as_array().unwrap();
    assert_eq!(masses.len() as u64, s["n_fragments"].as_u64().unwrap());
    let total: f64 = masses.iter().map(|m| m.as_f64().unwrap()).sum();
    assert!((total - s["natural_units"]["total_mass"].as_f64().unwrap()).abs() < 1e-9 * total);
    let csv = std::fs::read_to_string(out.join("series.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    // t, the simulation's scalars in the order of its table, residual, step (docs/cli.md).
    let mut columns = vec!["t"];
    columns.extend(sim_core::Scalars::FIELDS.iter().map(|f| f.name));
    columns.extend(["residual", "step"]);
    assert_eq!(header, columns);
    assert!(header.contains(&"broken_bonds") && header.contains(&"n_fragments"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    // At least 50 samples per breathing period over the simulated time.
    let period = s["natural_units"]["breathing_period"].as_f64().unwrap();
    let t_end = s["sim_time"].as_f64().unwrap();
    assert!(
        rows.len() as f64 >= 50.0 * t_end / period - 2.0,
        "{} rows",
        rows.len()
    );
    assert!(rows.windows(2).all(|w| w[1][0] > w[0][0]));
    // The same config gives the same summary (but for wall times).
    let out2 = dir.join("out2");
    let st = run_seed3(&cfg, &out2, &["--threads", "1"]);
    assert!(st.success());
    let mut a = s.clone();
    let mut b: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out2.join("summary.json")).unwrap()).unwrap();
    for v in [&mut a, &mut b] {
        for k in ["wall_s", "counters", "threads"] {
            v.as_object_mut().unwrap().remove(k);
        }
    }
    assert_eq!(a, b);
    check_fragments(&out, &s);
    // fragments.json does not depend on the thread count either.
    let read = |d: &std::path::Path| std::fs::read(d.join("fragments.json")).unwrap();
    assert!(
        read(&out) == read(&out2),
        "fragments.json differs with --threads 1"
    );
}

/// `--figure3-at`: a strip with a panel per time, the bonds broken since the panel before
/// counted and drawn in red; times out of order are bad input naming the option.
#[test]
fn run_figure3_at_writes_a_strip_of_panels() {
    let (dir, cfg) = impact_config("figure3-at", 1000, 3.0);
    let out = dir.join("out");
    // The last panel after the run's end (its last step may pass max_time = 3).
    assert!(run_seed3(&cfg, &out, &["--figure3-at", "0.5,1,4"]).success());
    let svg = std::fs::read_to_string(out.join("figure3-at.svg")).unwrap();
    assert_eq!(svg.matches(" R/c: ").count(), 3, "three panels");
    assert!(svg.contains("t = 0.5 R/c") && svg.contains("t = 4 R/c"));
    let new: Vec<u64> = svg
        .split(" new broken bonds")
        .filter_map(|p| p.rsplit(": ").next()?.parse().ok())
        .collect();
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    // The run ends before the last panel: the panels' new bonds add up to all of them.
    assert_eq!(
        new.iter().sum::<u64>(),
        s["broken_bonds"].as_u64().unwrap(),
        "{new:?}"
    );
    assert!(new[1] + new[2] > 0, "{new:?}");
    assert!(svg.contains("#d7191c"), "new cracks in red");

    let bad = bin()
        .args(["run", "--config", cfg.to_str().unwrap(), "-q", "--out"])
        .arg(dir.join("bad"))
        .args(["--figure3-at", "2,1"])
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(
        err.contains("--figure3-at") && err.contains("ascending"),
        "{err}"
    );
}

/// fragments.json against the summary: every node in exactly its fragment, the masses those
/// of the summary, and the sums over fragments (mass, momentum, kinetic energy as rigid plus
/// internal) the totals over the nodes.
fn check_fragments(out: &std::path::Path, summary: &serde_json::Value) {
    let text = std::fs::read_to_string(out.join("fragments.json")).unwrap();
    let f: serde_json::Value = serde_json::from_str(&text).unwrap();
    let num = |v: &serde_json::Value| v.as_f64().unwrap();
    let ids: Vec<u64> = f["fragment_ids"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap())
        .collect();
    assert_eq!(ids.len() as u64, summary["n_nodes"].as_u64().unwrap());
    let frags = f["fragments"].as_array().unwrap();
    assert_eq!(f["n_fragments"], summary["n_fragments"]);
    assert!(frags.len() > 1, "the test run breaks the shell");
    let masses: Vec<f64> = frags.iter().map(|g| num(&g["mass"])).collect();
    let summary_masses: Vec<f64> = summary["fragment_masses"]
        .as_array()
        .unwrap()
        .iter()
        .map(num)
        .collect();
    assert_eq!(masses, summary_masses, "largest first, as in the summary");
    let mut seen = vec![false; ids.len()];
    let (mut mass, mut momentum, mut kinetic) = (0.0, [0.0; 3], 0.0);
    for g in frags {
        let id = g["id"].as_u64().unwrap();
        let nodes = g["node_indices"].as_array().unwrap();
        assert_eq!(nodes.len() as u64, g["nodes"].as_u64().unwrap());
        for n in nodes {
            let n = n.as_u64().unwrap() as usize;
            assert!(!seen[n] && ids[n] == id, "node {n} in fragment {id}");
            seen[n] = true;
        }
        let rigid = num(&g["rigid_kinetic"]);
        let split = num(&g["translational_kinetic"]) + num(&g["rotational_kinetic"]);
        assert!((rigid - split).abs() <= 1e-12 * rigid.max(1e-300));
        mass += num(&g["mass"]);
        for (k, p) in momentum.iter_mut().enumerate() {
            *p += num(&g["mass"]) * num(&g["velocity"][k]);
        }
        kinetic += rigid + num(&g["internal_kinetic"]);
    }
    assert!(seen.iter().all(|&s| s), "every node in a fragment");
    let t = &f["totals"];
    assert!((mass - num(&t["mass"])).abs() < 1e-12 * mass);
    assert!((kinetic - num(&t["kinetic"])).abs() < 1e-9 * kinetic);
    let scale = num(&t["mass"]) * (2.0 * kinetic / mass).sqrt();
    for (k, p) in momentum.iter().enumerate() {
        assert!(
            (p - num(&t["momentum"][k])).abs() < 1e-9 * scale,
            "momentum {k}"
        );
    }
    // The totals are of the velocities half a step after the summary's synchronised ones.
    let e = &summary["energy"];
    let summary_kinetic = num(&e["kinetic"]) + num(&e["rotational"]);
    assert!((num(&t["kinetic"]) / summary_kinetic - 1.0).abs() < 1e-2);
}

/// Runs with a config text and overrides; expects exit code 2 and a one-line error naming `field`.
fn expect_bad(config: &str, sets: &[&str], field: &str) {
    let dir = temp_dir("bad");
    let cfg = dir.join("c.json");
    std::fs::write(&cfg, config).unwrap();
    let mut cmd = bin();
    cmd.args([
        "run",
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        dir.join("o").to_str().unwrap(),
        "-q",
    ]);
    for s in sets {
        cmd.args(["--set", s]);
    }
    let out = cmd.output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        out.status.code(),
        Some(2),
        "config {config} {sets:?}: {err}"
    );
    assert_eq!(err.trim().lines().count(), 1, "not one line: {err}");
    assert!(err.contains(field), "error does not name {field}: {err}");
    assert!(!err.contains("panicked"));
    assert!(!dir.join("o").join("summary.json").exists());
}

#[test]
fn bad_configs_are_rejected_with_the_field_named() {
    expect_bad(r#"{"nodes": 1000, "colour": 3}"#, &[], "colour");
    expect_bad(r#"{"nodes": "many"}"#, &[], "nodes");
    expect_bad(r#"{"damping": "NaN"}"#, &[], "damping");
    expect_bad("{}", &["damping=NaN"], "damping");
    expect_bad("{}", &["breaking_strain=-1"], "breaking_strain");
    expect_bad("{}", &["breaking_strain=1e400"], "breaking_strain");
    expect_bad(r#"{"nodes": 3}"#, &[], "nodes");
    expect_bad(r#"{"nodes": 50000000}"#, &[], "nodes");
    expect_bad(r#"{"nodes": -5}"#, &[], "nodes");
    expect_bad(r#"{"loading": {"kind": "impact"}}"#, &[], "loading");
    expect_bad(
        r#"{"loading": {"kind": "pressure", "pressure_ratio": 1, "pressure": 2}}"#,
        &[],
        "loading",
    );
    expect_bad(r#"{"loading": {"kind": "explode"}}"#, &[], "loading");
    expect_bad(
        "{}",
        &["loading.pressure_ratio=-0.5"],
        "loading.pressure_ratio",
    );
    expect_bad("{}", &["dt_fraction=0"], "dt_fraction");
    expect_bad("{}", &["min_separation=0.9"], "min_separation");
    expect_bad("{\"nodes\": ", &[], "config");
    expect_bad("[1, 2]", &[], "config");
    expect_bad("{}", &["novalue"], "--set");
}

#[test]
fn mesh_export_is_consistent() {
    let dir = temp_dir("mesh");
    let f = dir.join("m.json");
    let st = bin()
        .args([
            "mesh",
            "--nodes",
            "500",
            "--seed",
            "2",
            "--out",
            f.to_str().unwrap(),
        ])
        .status()
        .unwrap();
    assert!(st.success());
    let m: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&f).unwrap()).unwrap();
    let len = |k: &str| m[k].as_array().unwrap().len();
    assert_eq!(len("positions"), 500);
    assert_eq!(len("masses"), 500);
    assert_eq!(len("triangles"), 2 * 500 - 4);
    assert_eq!(len("bonds"), 3 * 500 - 6);
    assert_eq!(len("dual_lengths"), len("bonds"));
    assert_eq!(len("circumcentres"), len("triangles"));
    let area: f64 = m["cell_areas"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| a.as_f64().unwrap())
        .sum();
    assert!((area - 4.0 * std::f64::consts::PI).abs() < 1e-10);
    let out = bin()
        .args(["mesh", "--nodes", "2", "--out", f.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--nodes"));
}

#[test]
fn bench_accuracy_writes_table_csv_and_figure() {
    let dir = temp_dir("bench");
    let out = bin()
        .args(["bench", "accuracy", "--nodes", "300", "--repeat", "2"])
        .args(["--out", dir.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let csv = std::fs::read_to_string(dir.join("accuracy.csv")).unwrap();
    let rows: Vec<Vec<&str>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    // Both integrators at five time steps, every number finite; the reference row (Gear at the
    // smallest dt) differs from itself by exactly zero.
    assert_eq!(rows.len(), 10);
    for r in &rows {
        assert!(
            r[1..]
                .iter()
                .all(|x| x.parse::<f64>().is_ok_and(f64::is_finite)),
            "{r:?}"
        );
    }
    assert_eq!(rows.iter().filter(|r| r[0] == "gear").count(), 5);
    let reference = rows
        .iter()
        .find(|r| r[0] == "gear" && r[1] == "0.05")
        .unwrap();
    assert_eq!(reference[9].parse::<f64>().unwrap(), 0.0);
    // Smooth motion: Gear's energy error at dt_fraction 0.2 is far below Verlet's.
    let smooth = |name: &str| -> f64 {
        let r = rows.iter().find(|r| r[0] == name && r[1] == "0.2").unwrap();
        r[3].parse().unwrap()
    };
    assert!(smooth("gear") < 1e-2 * smooth("velocity_verlet"));
    let md = std::fs::read_to_string(dir.join("accuracy.md")).unwrap();
    assert_eq!(md.lines().filter(|l| l.starts_with("| gear")).count(), 5);
    let svg = std::fs::read_to_string(dir.join("accuracy.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    assert!(svg.contains("velocity_verlet") && svg.contains("gear"));
    // What went to stdout is the markdown table.
    assert_eq!(String::from_utf8_lossy(&out.stdout), md);
}

/// A small variant study end to end: its sweeps, the report in OUT and spliced into a
/// document between the markers (the prose around them kept), the pictures beside it.
#[test]
fn variants_study_writes_its_report_and_pictures() {
    let dir = temp_dir("variants");
    let spec = dir.join("variants.json");
    std::fs::write(
        &spec,
        r#"{"nodes": 400, "realizations": 2, "base": {"max_time": 4, "quiet_time": 1},
            "variants": [{"name": "springs", "about": "central springs",
                          "impact": [0.5, 3.0], "pressure": [0.3, 1.5]}]}"#,
    )
    .unwrap();
    let doc = dir.join("doc.md");
    std::fs::write(&doc, "# Variants\nprose before\n<!-- variants:begin -->\nold\n<!-- variants:end -->\nprose after\n").unwrap();
    let out = dir.join("out");
    let st = bin()
        .args(["variants", "--spec", spec.to_str().unwrap()])
        .args(["--out", out.to_str().unwrap(), "--jobs", "2"])
        .args(["--report", doc.to_str().unwrap()])
        .status()
        .unwrap();
    assert!(st.success());
    for kind in ["impact", "pressure"] {
        let csv = std::fs::read_to_string(out.join(format!("springs-{kind}.csv"))).unwrap();
        assert_eq!(
            csv.lines().count(),
            1 + 4,
            "{kind}: header and 2 loads x 2 seeds"
        );
        assert!(csv.lines().next().unwrap().contains("boundary_fraction"));
        let svg =
            std::fs::read_to_string(dir.join(format!("img/variants/springs-{kind}.svg"))).unwrap();
        assert_eq!(svg.matches("<polygon").count(), 400);
    }
    let text = std::fs::read_to_string(&doc).unwrap();
    assert!(text.starts_with("# Variants\nprose before\n<!-- variants:begin -->\n"));
    assert!(text.ends_with("<!-- variants:end -->\nprose after\n"));
    assert!(!text.contains("\nold\n"));
    assert!(text.contains("| springs | impact |") && text.contains("| springs | pressure |"));
    assert!(text.contains("](img/variants/springs-impact.svg)"));
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("](springs-pressure.svg)"));
    // An unknown variant name is refused before anything runs.
    let st = bin()
        .args(["variants", "--spec", spec.to_str().unwrap()])
        .args(["--out", out.to_str().unwrap(), "--only", "nope"])
        .output()
        .unwrap();
    assert_eq!(st.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&st.stderr).contains("no variant `nope`"));
}

/// `shellfrag compare`: two small sweeps of one physics agree, a sweep with other settings is
/// refused naming the setting (and compared with `--vary` it), files on one side are pooled,
/// and a missing masses file is named.
#[test]
fn compare_checks_two_sweeps_and_refuses_other_settings() {
    let dir = temp_dir("compare");
    let sweep = |name: &str, seed0: &str, damping: &str| {
        let out = dir.join(name);
        let status = bin()
            .args([
                "sweep",
                "--kind",
                "impact",
                "--loads",
                "1.2",
                "--realizations",
                "6",
            ])
            .args(["--seed0", seed0, "--jobs", "1", "-q"])
            .args(["--set", "nodes=300", "--set", "max_time=3"])
            .args(["--set", &format!("damping={damping}")])
            .args(["--out", out.to_str().unwrap()])
            .status()
            .unwrap();
        assert!(status.success(), "sweep {name}");
        out
    };
    let (a, b, other) = (
        sweep("a.csv", "1", "0"),
        sweep("b.csv", "7", "0"),
        sweep("c.csv", "1", "0.1"),
    );
    let compare = |x: &PathBuf, y: &PathBuf| {
        bin()
            .args(["compare", "--reference", x.to_str().unwrap()])
            .args(["--candidate", y.to_str().unwrap(), "--permutations", "500"])
            .output()
            .unwrap()
    };
    let same = compare(&a, &b);
    let table = String::from_utf8_lossy(&same.stdout);
    assert!(
        same.status.success(),
        "{table}{}",
        String::from_utf8_lossy(&same.stderr)
    );
    assert_eq!(
        table.lines().filter(|l| l.contains("| agrees |")).count(),
        5,
        "{table}"
    );
    let refused = compare(&a, &other);
    let err = String::from_utf8_lossy(&refused.stderr);
    assert_eq!(refused.status.code(), Some(2), "{err}");
    assert!(err.contains("damping: 0.0") && err.contains("0.1"), "{err}");
    // A setting named by --vary is compared, and said to be varied.
    let varied = bin()
        .args(["compare", "--reference", a.to_str().unwrap()])
        .args([
            "--candidate",
            other.to_str().unwrap(),
            "--permutations",
            "500",
        ])
        .args(["--vary", "damping"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&varied.stderr);
    assert_ne!(varied.status.code(), Some(2), "{err}");
    assert!(err.contains("settings varied: damping"), "{err}");
    // Files on one side are pooled: 12 realizations against the same 12.
    let both = format!("{},{}", a.display(), b.display());
    let pooled = bin()
        .args(["compare", "--reference", &both, "--candidate", &both])
        .args(["--permutations", "500"])
        .output()
        .unwrap();
    let table = String::from_utf8_lossy(&pooled.stdout);
    assert!(pooled.status.success(), "{table}");
    assert!(table.contains("| 12 / 12 |"), "{table}");
    std::fs::remove_file(dir.join("b.masses.jsonl")).unwrap();
    let missing = compare(&a, &b);
    let err = String::from_utf8_lossy(&missing.stderr);
    assert_eq!(missing.status.code(), Some(2), "{err}");
    assert!(err.contains("b.masses.jsonl"), "{err}");
}
