//! Tests of the sweep runner: shards, resuming, refinement, the sweep record.

use super::*;
use crate::sweep_file::SweepRun;
use sim_core::Loading;

fn spec(out: &Path, shard: Shard) -> SweepSpec {
    SweepSpec {
        base: RunConfig {
            nodes: 300,
            max_time: 3.0,
            quiet_time: 1.0,
            ..RunConfig::default()
        },
        kind: LoadKind::Impact,
        loads: vec![0.8, 1.5],
        raw: false,
        realizations: 3,
        seed0: 7,
        shard,
        out: out.to_path_buf(),
        jobs: Some(2),
        refine: 0,
        refine_with: Vec::new(),
        quiet: true,
    }
}

fn shard(s: &str) -> Shard {
    s.parse().unwrap()
}

/// Rows sorted, without the wall and CPU time columns (the only non-deterministic ones).
fn rows(p: &Path) -> Vec<String> {
    let t = std::fs::read_to_string(p).unwrap();
    let mut v: Vec<String> = t
        .lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            f[..f.len() - 2].join(",")
        })
        .collect();
    v.sort();
    v
}

fn masses(p: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_to_string(masses_path(p))
        .unwrap()
        .lines()
        .map(String::from)
        .collect();
    v.sort();
    v
}

fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("shellfrag-sweep-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn shards_and_the_grid() {
    assert_eq!(shard("1/4"), Shard { index: 1, count: 4 });
    assert!("4/4".parse::<Shard>().is_err());
    assert!("1".parse::<Shard>().is_err());
    let g = grid(&[1.0, 2.0], 3, 10, shard("1/2"));
    assert_eq!(g.iter().map(|r| r.index).collect::<Vec<_>>(), vec![1, 3, 5]);
    assert_eq!(g[1].seed, 10);
    assert_eq!(g[1].load, 2.0);
}

#[test]
fn a_pressure_sweep_keeps_the_base_split_vent_and_leak() {
    let base = RunConfig {
        loading: Loading::Pressure {
            pressure: None,
            pressure_ratio: None,
            pressure_split: sim_core::PressureSplit::Barycentric,
            vent: true,
            leak_speed: 0.5,
            escape_fraction: Some(0.1),
        },
        ..RunConfig::default()
    };
    let c = run_config(&base, LoadKind::Pressure, false, 0.5, 3).unwrap();
    assert_eq!(
        c.loading,
        Loading::Pressure {
            pressure: None,
            pressure_ratio: Some(0.5),
            pressure_split: sim_core::PressureSplit::Barycentric,
            vent: true,
            leak_speed: 0.5,
            escape_fraction: Some(0.1),
        }
    );
    assert_eq!((c.seed, c.record), (3, false));
    let c = run_config(&base, LoadKind::Impact, true, 2.0, 1).unwrap();
    assert_eq!(
        c.loading,
        Loading::Impact {
            velocity: Some(2.0),
            energy_ratio: None
        }
    );
    let e = run_config(&base, LoadKind::Impact, false, -1.0, 1).unwrap_err();
    assert!(e.to_string().contains("loading.energy_ratio"), "{e}");
}

#[test]
fn a_plate_sweep_keeps_the_base_plate() {
    let plate = Loading::Plate {
        velocity: None,
        energy_ratio: Some(9.0),
        gap: 0.2,
        contact_stiffness: 3.0,
        friction: 0.4,
    };
    let base = RunConfig {
        loading: plate.clone(),
        ..RunConfig::default()
    };
    let c = run_config(&base, LoadKind::Plate, true, 0.7, 2).unwrap();
    let Loading::Plate {
        velocity,
        energy_ratio,
        gap,
        contact_stiffness,
        friction,
    } = c.loading
    else {
        panic!("a plate loading, got {:?}", c.loading)
    };
    assert_eq!((velocity, energy_ratio), (Some(0.7), None));
    assert_eq!((gap, contact_stiffness, friction), (0.2, 3.0, 0.4));
    let c = run_config(&RunConfig::default(), LoadKind::Plate, false, 0.3, 1).unwrap();
    assert_eq!(c.loading, Loading::plate(0.3));
}

#[test]
fn shards_merge_to_the_unsharded_sweep() {
    let d = tmpdir("shards");
    let full = d.join("full.csv");
    run_sweep(&spec(&full, Shard::ALL)).unwrap();
    let mut merged_rows = Vec::new();
    let mut merged_masses = Vec::new();
    for i in 0..3 {
        let p = d.join(format!("s{i}.csv"));
        run_sweep(&spec(&p, shard(&format!("{i}/3")))).unwrap();
        merged_rows.extend(rows(&p));
        merged_masses.extend(masses(&p));
    }
    merged_rows.sort();
    merged_masses.sort();
    assert_eq!(rows(&full).len(), 6);
    assert_eq!(merged_rows, rows(&full));
    assert_eq!(merged_masses, masses(&full));
}

#[test]
fn interrupted_sweep_resumes_without_redoing_runs() {
    let d = tmpdir("resume");
    let full = d.join("full.csv");
    run_sweep(&spec(&full, Shard::ALL)).unwrap();
    // Simulate an interruption: keep the header, 2 complete rows and a torn third row; the
    // masses file has one extra (orphan) line.
    let text = std::fs::read_to_string(&full).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let p = d.join("part.csv");
    std::fs::write(
        &p,
        format!(
            "{}\n{}\n{}\n{}",
            lines[0],
            lines[1],
            lines[2],
            &lines[3][..10]
        ),
    )
    .unwrap();
    let mtext = std::fs::read_to_string(masses_path(&full)).unwrap();
    let mlines: Vec<&str> = mtext.lines().collect();
    let keep: Vec<&str> = mlines
        .iter()
        .copied()
        .filter(|m| {
            let v: serde_json::Value = serde_json::from_str(m).unwrap();
            [lines[1], lines[2], lines[3]].iter().any(|row| {
                let f: Vec<&str> = row.split(',').collect();
                f[1].parse::<f64>().unwrap() == v["load"].as_f64().unwrap()
                    && f[3].parse::<u64>().unwrap() == v["seed"].as_u64().unwrap()
            })
        })
        .collect();
    assert_eq!(keep.len(), 3);
    std::fs::write(masses_path(&p), keep.join("\n") + "\n").unwrap();
    let out = run_sweep(&spec(&p, Shard::ALL)).unwrap();
    assert_eq!(out.skipped, 2);
    assert_eq!(out.ran, 4);
    assert_eq!(rows(&p), rows(&full));
    assert_eq!(masses(&p), masses(&full));
    // A second resume has nothing left to do.
    let again = run_sweep(&spec(&p, Shard::ALL)).unwrap();
    assert_eq!((again.ran, again.skipped), (0, 6));
}

#[test]
fn refined_shards_merge_to_the_refined_sweep() {
    let d = tmpdir("refine");
    let refined = |out: &Path, s: Shard, with: Vec<PathBuf>| SweepSpec {
        loads: vec![0.8, 1.4, 2.0],
        realizations: 2,
        refine: 2,
        refine_with: with,
        ..spec(out, s)
    };
    let full = d.join("full.csv");
    let o = run_sweep(&refined(&full, Shard::ALL, Vec::new())).unwrap();
    assert_eq!(o.refined.len(), 2);
    assert_eq!((o.ran, o.skipped), (10, 0));
    let again = run_sweep(&refined(&full, Shard::ALL, Vec::new())).unwrap();
    assert_eq!(
        (again.ran, again.skipped, again.refined),
        (0, 10, o.refined.clone())
    );
    let paths: Vec<PathBuf> = (0..2).map(|i| d.join(format!("s{i}.csv"))).collect();
    for (i, p) in paths.iter().enumerate() {
        run_sweep(&SweepSpec {
            refine: 0,
            ..refined(p, shard(&format!("{i}/2")), Vec::new())
        })
        .unwrap();
    }
    // Without the other shard's rows the coarse grid is incomplete.
    assert!(run_sweep(&refined(&paths[0], shard("0/2"), Vec::new())).is_err());
    let mut merged = Vec::new();
    for (i, p) in paths.iter().enumerate() {
        let other = vec![paths[1 - i].clone()];
        let s = run_sweep(&refined(p, shard(&format!("{i}/2")), other)).unwrap();
        assert_eq!(s.refined, o.refined);
        merged.extend(rows(p));
    }
    merged.sort();
    assert_eq!(merged, rows(&full));
}

/// A one-run sweep (fast), with `damping` and `nodes` set.
fn small(out: &Path, damping: f64, nodes: usize) -> SweepSpec {
    let mut s = spec(out, Shard::ALL);
    s.base.damping = damping;
    s.base.nodes = nodes;
    s.loads = vec![0.8];
    s.realizations = 1;
    s
}

#[test]
fn resuming_with_other_settings_is_refused_by_name() {
    let d = tmpdir("record-resume");
    let p = d.join("a.csv");
    run_sweep(&small(&p, 0.1, 300)).unwrap();
    let rec = SweepRecord::read(&p).unwrap().unwrap();
    assert_eq!(rec.base["damping"], 0.1);
    assert_eq!(rec.program, crate::sweep_file::record::program_version());
    let e = run_sweep(&small(&p, 0.2, 300)).unwrap_err();
    assert!(e.is_bad_input());
    let text = e.to_string();
    assert!(
        text.contains("damping: 0.1 (in the file) vs 0.2 (now)"),
        "{text}"
    );
    // The node count is a setting of one sweep file too.
    let text = run_sweep(&small(&p, 0.1, 400)).unwrap_err().to_string();
    assert!(
        text.contains("nodes: 300 (in the file) vs 400 (now)"),
        "{text}"
    );
    // Nothing was appended by the refused invocations; the same settings resume.
    assert_eq!(rows(&p).len(), 1);
    let again = run_sweep(&small(&p, 0.1, 300)).unwrap();
    assert_eq!((again.ran, again.skipped), (0, 1));
}

#[test]
fn merging_sweeps_with_other_settings_is_refused_but_other_sizes_merge() {
    let d = tmpdir("record-merge");
    let (a, b, c) = (d.join("a.csv"), d.join("b.csv"), d.join("c.csv"));
    run_sweep(&small(&a, 0.1, 300)).unwrap();
    run_sweep(&small(&b, 0.3, 300)).unwrap();
    run_sweep(&small(&c, 0.1, 350)).unwrap();
    let e = read_runs(&[a.clone(), b.clone()]).err().unwrap();
    assert!(e.contains("refusing to merge"), "{e}");
    assert!(
        e.contains(&format!(
            "damping: 0.1 ({}) vs 0.3 ({})",
            a.display(),
            b.display()
        )),
        "{e}"
    );
    let merged = read_runs(&[a.clone(), c.clone()]).unwrap();
    assert_eq!(merged.runs.len(), 2);
    assert!(merged.warnings.is_empty());
}

#[test]
fn a_sweep_file_without_a_record_is_read_and_resumed_with_a_warning() {
    let d = tmpdir("record-old");
    let (a, b) = (d.join("a.csv"), d.join("b.csv"));
    let other = |out: &Path| SweepSpec {
        seed0: 8,
        ..small(out, 0.3, 300)
    };
    run_sweep(&small(&a, 0.1, 300)).unwrap();
    run_sweep(&other(&b)).unwrap();
    std::fs::remove_file(record_path(&b)).unwrap();
    let merged = read_runs(&[a.clone(), b.clone()]).unwrap();
    assert_eq!(merged.runs.len(), 2);
    assert_eq!(merged.warnings.len(), 1);
    assert!(
        merged.warnings[0].contains("no sweep record"),
        "{:?}",
        merged.warnings
    );
    // Resuming it checks nothing, skips its run and records the settings from then on.
    let again = run_sweep(&other(&b)).unwrap();
    assert_eq!((again.ran, again.skipped), (0, 1));
    assert_eq!(SweepRecord::read(&b).unwrap().unwrap().base["damping"], 0.3);
}

#[test]
fn the_progress_line_says_which_run_finished() {
    let d = tmpdir("progress");
    let p = d.join("a.csv");
    let s = small(&p, 0.1, 300);
    let cfg = run_config(&s.base, s.kind, false, 0.8, 7).unwrap();
    let summary = Simulation::new(&cfg)
        .unwrap()
        .run(&mut [], &RunControl::default());
    let r = GridRun {
        index: 0,
        load: 0.8,
        seed: 7,
    };
    let line = progress_line(3, 40, LoadKind::Impact, &r, &summary, 147.6);
    let want = format!(
        "[3/40] impact N={} load=0.8 seed=7 M_max={:.3} cpu=148s",
        summary.n_nodes, summary.m_max_over_m_tot
    );
    assert_eq!(line, want);
}

#[test]
fn a_run_of_a_summary_is_the_run_its_sweep_file_reads_back_as() {
    let d = tmpdir("of-summary");
    let p = d.join("a.csv");
    let s = small(&p, 0.1, 300);
    let cfg = run_config(&s.base, s.kind, false, 1.5, 7).unwrap();
    let summary = Simulation::new(&cfg)
        .unwrap()
        .run(&mut [], &RunControl::default());
    assert!(summary.n_fragments > 2, "the run broke");
    let row = csv_row(LoadKind::Impact, 1.5, &summary, 0.5, 0.25);
    std::fs::write(&p, format!("{}\n{row}\n", COLUMNS.join(","))).unwrap();
    std::fs::write(masses_path(&p), format!("{}\n", masses_line(1.5, &summary))).unwrap();
    let read = read_runs(std::slice::from_ref(&p)).unwrap().runs.remove(0);
    let made = SweepRun::of_summary(LoadKind::Impact, 1.5, &summary);
    let same = |a: f64, b: f64| a == b || (a.is_nan() && b.is_nan());
    assert_eq!(
        (
            &made.kind,
            made.load,
            made.seed,
            made.n_nodes,
            &made.stop_reason
        ),
        (
            &read.kind,
            read.load,
            read.seed,
            read.n_nodes,
            &read.stop_reason
        )
    );
    assert_eq!(made.masses, read.masses);
    let numbers = |r: &SweepRun| {
        [
            r.m_max,
            r.mbar,
            r.n_fragments,
            r.damping,
            r.cracks.broken_fraction,
            r.cracks.boundary_fraction,
            r.cracks.clusters,
            r.cracks.time_to_half,
            r.cracks.time_to_90,
        ]
    };
    for (a, b) in numbers(&made).into_iter().zip(numbers(&read)) {
        assert!(same(a, b), "{a} vs {b}");
    }
}
