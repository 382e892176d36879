//! Wall time of each mesh-generation stage: `cargo run --release -p sim-core --example mesh_stages -- 1000000`.

use sim_core::geometry::placement::{place_points, Placement};
use sim_core::geometry::sfc::sort_along_curve;
use sim_core::geometry::triangulation::triangulate_sphere;
use sim_core::geometry::Mesh;
use std::time::Instant;

fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(1_000_000);
    let t = Instant::now();
    let mut pts = place_points(n, 1.0, Placement::PoissonDisk, 0.5, 1).expect("placement");
    let t_place = t.elapsed().as_secs_f64();
    let t = Instant::now();
    sort_along_curve(&mut pts, 1.0);
    let t_sort = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let tris = triangulate_sphere(&pts).expect("triangulation");
    let t_tri = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let mesh = Mesh::from_points(pts, 1.0).expect("mesh");
    let t_all = t.elapsed().as_secs_f64();
    println!(
        "n={n} place {t_place:.3} s, sort {t_sort:.3} s, triangulate {t_tri:.3} s, triangulate+bonds+voronoi {t_all:.3} s ({} triangles)",
        tris.len().max(mesh.triangles.len())
    );
}
