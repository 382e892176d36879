//! The plate in the stream: the topology a real server sends for a plate throw carries the plane
//! (docs/protocol.md, topology flag bit 1 and the plate block), where the shell's own
//! coordinates put it, in the full and the compact topology and in the replay of a finished run
//! from its files; impact and pressure runs carry none.

use shellfrag_e2e::client::{watch_query, StreamLog};
use shellfrag_e2e::protocol::Plate;
use shellfrag_e2e::{Server, TempDir};
use std::time::Duration;

const GAP: f64 = 0.02;

/// Both topologies of a finished run, decoded and checked by the reference client.
fn both_layouts(s: &Server, id: &str) -> [StreamLog; 2] {
    [
        "fps=30",
        "fps=30&topology=compact&positions=q16changes&ids=delta",
    ]
    .map(|query| {
        let log = watch_query(s.addr, id, query, false);
        log.assert_clean();
        assert!(log.topology.is_some(), "{query}: no topology");
        assert!(log.final_frame.is_some(), "{query}: no final frame");
        log
    })
}

fn finished(s: &Server, cfg: serde_json::Value) -> String {
    let id = s.submit_springs(&cfg);
    let status = s.wait_done(&id, Duration::from_secs(120));
    assert_eq!(status["state"], "completed", "{status}");
    id
}

/// The lowest z of the positions x, y, z, ...
fn lowest(xyz: impl Iterator<Item = f64>) -> f64 {
    xyz.skip(2).step_by(3).fold(f64::INFINITY, f64::min)
}

#[test]
fn a_plate_throw_streams_its_plate_and_other_loads_none() {
    let dir = TempDir::new("plate-stream");
    let s = Server::start(dir.path(), &[]);
    // Contact starts after GAP R / v0 (v0 about 0.02 c at E0 = 0.5 E*): about 1 R/c, so at
    // 3 R/c the shell presses on the plate.
    let plate_run = finished(
        &s,
        serde_json::json!({"nodes": 1500, "seed": 2, "max_time": 3, "quiet_time": 3,
            "loading": {"kind": "plate", "energy_ratio": 0.5, "gap": GAP}}),
    );
    for log in both_layouts(&s, &plate_run) {
        let topo = log.topology.as_ref().unwrap();
        let r = topo.radius;
        let plate = topo.plate.expect("a plate throw's topology has the plate");
        // The plane GAP R below the lowest node at t = 0 (the f32 positions the stream sent).
        let z0 = lowest(topo.positions.iter().map(|&x| x as f64));
        let want = Plate {
            centre: [0.0, 0.0, plate.centre[2]],
            normal: [0.0, 0.0, 1.0],
            half_width: 2.0 * r,
        };
        assert_eq!(plate, want);
        let z_p = plate.centre[2];
        assert!(
            (z_p - (z0 - GAP * r)).abs() < 1e-6 * r,
            "plate at {z_p}, lowest node {z0}"
        );
        // In the nodes' coordinates: the shell ends pressed onto that plane (a small
        // penetration of the penalty contact), neither above it nor through it.
        let last = log
            .final_frame
            .as_ref()
            .unwrap()
            .positions
            .as_ref()
            .unwrap();
        let z1 = lowest(last.iter().copied());
        assert!(
            z1 < z_p && z1 > z_p - 0.05 * r,
            "lowest node at the end {z1}, plate {z_p}"
        );
    }

    for loading in [
        serde_json::json!({"kind": "impact", "energy_ratio": 0.5}),
        serde_json::json!({"kind": "pressure", "pressure_ratio": 0.5}),
    ] {
        let id = finished(
            &s,
            serde_json::json!({"nodes": 1500, "seed": 2, "max_time": 1, "loading": loading}),
        );
        for log in both_layouts(&s, &id) {
            let plate = log.topology.as_ref().unwrap().plate;
            assert_eq!(plate, None, "{loading}");
        }
    }

    // A server started again replays the finished plate run from its files, plate included.
    drop(s);
    let s = Server::start(dir.path(), &[]);
    for log in both_layouts(&s, &plate_run) {
        assert_eq!(log.frames, 1, "replayed from disk: one final frame");
        let plate = log.topology.as_ref().unwrap().plate;
        assert!(plate.is_some_and(|p| p.normal == [0.0, 0.0, 1.0]));
    }
}
