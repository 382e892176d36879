//! The paper's Figure 3 as an SVG picture: the final state projected back onto the initial
//! sphere, each node's Voronoi cell filled with its fragment's colour, the cracks (the dual
//! Voronoi edges of the broken bonds) drawn as black lines. Two orthographic views, the front
//! and the back hemisphere, side by side.

use glam::DVec3;
use shellfrag_palette::{fragment_colour, hex};
use sim_core::{Loading, Mesh, RunSummary, Simulation};
use std::fmt::Write;

/// Pixels of one hemisphere's view.
pub(crate) const VIEW: f64 = 420.0;
pub(crate) const MARGIN: f64 = 16.0;
/// The direction the front hemisphere is seen from.
pub(crate) fn front() -> DVec3 {
    DVec3::new(1.0, 0.6, 0.8).normalize()
}

/// The picture's inputs: the mesh at rest, the final fragment id of every node, and the
/// bonds that broke.
pub struct Figure3<'a> {
    pub mesh: &'a Mesh,
    pub labels: &'a [u32],
    pub broken: &'a [u32],
    /// The id of the largest fragment by mass (drawn grey, as on the page).
    pub largest: u32,
    /// A line of text under the views (the run's load and its crack diagnostics).
    pub caption: &'a str,
}

/// A fragment's fill colour: white for single nodes (dust, which Figure 3 leaves blank), and
/// otherwise the colour the page's 3D view and the recording give the fragment.
fn colour(id: u32, size: u32, largest: u32) -> String {
    if size <= 1 {
        return "#ffffff".into();
    }
    hex(fragment_colour(id, largest))
}

/// The picture of a finished run, captioned with its load and its crack diagnostics (what
/// `shellfrag run` and the server write as figure3.svg).
pub fn run_picture(sim: &mut Simulation, summary: &RunSummary) -> String {
    let load = match summary.config.loading {
        Loading::Impact { .. } => format!("impact E0/E* = {:.4}", summary.load.energy_ratio),
        Loading::Pressure { .. } => format!("pressure P0/P* = {:.4}", summary.load.pressure_ratio),
        Loading::Plate { .. } => format!("plate E0/E* = {:.4}", summary.load.energy_ratio),
    };
    let c = &summary.cracks;
    let caption = format!(
        "N = {}, {load}: {} fragments, M_max/M_tot {:.3}, broken {:.3}, on boundaries {:.2}, {} crack clusters",
        summary.n_nodes,
        summary.n_fragments,
        summary.m_max_over_m_tot,
        c.broken_fraction,
        c.boundary_fraction,
        c.clusters
    );
    let broken: Vec<u32> = sim.broken_log().iter().map(|b| b.bond).collect();
    let labels = sim.fragment_ids().to_vec();
    let largest = sim.fragments().first().map_or(0, |&(id, _)| id);
    Figure3 {
        mesh: sim.mesh(),
        labels: &labels,
        broken: &broken,
        largest,
        caption: &caption,
    }
    .svg()
}

impl Figure3<'_> {
    /// The SVG text.
    pub fn svg(&self) -> String {
        let mesh = self.mesh;
        let n = mesh.n_nodes();
        let mut size = vec![0u32; n];
        for &l in self.labels {
            size[l as usize] += 1;
        }
        let cells = voronoi_cells(mesh);
        let width = 2.0 * VIEW + 3.0 * MARGIN;
        let height = VIEW + 2.0 * MARGIN + 24.0;
        let mut s = String::with_capacity(64 * n);
        let _ = write!(
            s,
            r##"<svg xmlns="http://www.w3.org/2000/svg" width="{width:.0}" height="{height:.0}" viewBox="0 0 {width:.0} {height:.0}" font-family="sans-serif" font-size="13"><rect width="100%" height="100%" fill="#ffffff"/>"##
        );
        let views = [front(), -front()];
        for (k, view) in views.into_iter().enumerate() {
            let ox = MARGIN + k as f64 * (VIEW + MARGIN);
            let p = Projection::new(view, mesh.radius, ox, MARGIN);
            let _ = write!(
                s,
                r##"<circle cx="{:.1}" cy="{:.1}" r="{:.1}" fill="#f4f4f4" stroke="#888" stroke-width="0.8"/>"##,
                ox + VIEW / 2.0,
                MARGIN + VIEW / 2.0,
                VIEW / 2.0
            );
            self.draw_cells(&mut s, &p, &cells, &size);
            self.draw_cracks(&mut s, &p, self.broken, "#000", 1.1);
        }
        let _ = write!(
            s,
            r##"<text x="{MARGIN}" y="{:.0}">{}</text></svg>"##,
            height - 10.0,
            escape(self.caption)
        );
        s
    }

    /// The cells of the hemisphere `p` sees, each in its fragment's colour (`size`: nodes per
    /// fragment id).
    pub(crate) fn draw_cells(
        &self,
        s: &mut String,
        p: &Projection,
        cells: &[Vec<DVec3>],
        size: &[u32],
    ) {
        for (i, cell) in cells.iter().enumerate() {
            let centre = DVec3::from_array(self.mesh.positions[i]);
            if centre.dot(p.view) <= 0.0 {
                continue;
            }
            let id = self.labels[i];
            let _ = write!(
                s,
                r#"<polygon fill="{}" points=""#,
                colour(id, size[id as usize], self.largest)
            );
            for c in cell {
                let (x, y) = p.at(*c);
                let _ = write!(s, "{x:.1},{y:.1} ");
            }
            s.push_str(r#""/>"#);
        }
    }

    /// The dual Voronoi edges of `bonds` that `p` sees, as one path.
    pub(crate) fn draw_cracks(
        &self,
        s: &mut String,
        p: &Projection,
        bonds: &[u32],
        colour: &str,
        width: f64,
    ) {
        let _ = write!(
            s,
            r#"<path stroke="{colour}" stroke-width="{width}" fill="none" stroke-linecap="round" d=""#
        );
        for &b in bonds {
            let [t1, t2] = self.mesh.bond_triangles[b as usize];
            let (a, c) = (
                DVec3::from_array(self.mesh.circumcentres[t1 as usize]),
                DVec3::from_array(self.mesh.circumcentres[t2 as usize]),
            );
            if a.dot(p.view) <= 0.0 || c.dot(p.view) <= 0.0 {
                continue;
            }
            let ((x1, y1), (x2, y2)) = (p.at(a), p.at(c));
            let _ = write!(s, "M{x1:.1} {y1:.1}L{x2:.1} {y2:.1}");
        }
        s.push_str(r#""/>"#);
    }
}

/// Orthographic view along `view` onto a square of side VIEW at (ox, oy).
pub(crate) struct Projection {
    view: DVec3,
    right: DVec3,
    up: DVec3,
    scale: f64,
    cx: f64,
    cy: f64,
}

impl Projection {
    pub(crate) fn new(view: DVec3, radius: f64, ox: f64, oy: f64) -> Projection {
        let right = DVec3::Z.cross(view).normalize();
        let up = view.cross(right);
        Projection {
            view,
            right,
            up,
            scale: 0.5 * VIEW / radius,
            cx: ox + 0.5 * VIEW,
            cy: oy + 0.5 * VIEW,
        }
    }

    fn at(&self, p: DVec3) -> (f64, f64) {
        (
            self.cx + self.scale * p.dot(self.right),
            self.cy - self.scale * p.dot(self.up),
        )
    }
}

/// Each node's Voronoi cell: the circumcentres of its triangles in angular order about it.
pub(crate) fn voronoi_cells(mesh: &Mesh) -> Vec<Vec<DVec3>> {
    let mut around: Vec<Vec<u32>> = vec![Vec::new(); mesh.n_nodes()];
    for (t, tri) in mesh.triangles.iter().enumerate() {
        for &c in tri {
            around[c as usize].push(t as u32);
        }
    }
    around
        .iter()
        .enumerate()
        .map(|(i, ts)| {
            let centre = DVec3::from_array(mesh.positions[i]);
            let normal = centre.normalize();
            let u = normal.any_orthonormal_vector();
            let w = normal.cross(u);
            let mut pts: Vec<(f64, DVec3)> = ts
                .iter()
                .map(|&t| {
                    let c = DVec3::from_array(mesh.circumcentres[t as usize]);
                    let d = c - centre;
                    (d.dot(w).atan2(d.dot(u)), c)
                })
                .collect();
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            pts.into_iter().map(|(_, c)| c).collect()
        })
        .collect()
}

pub(crate) fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

#[cfg(test)]
mod tests {
    use super::*;
    use sim_core::fragments::label_fragments;
    use sim_core::Placement;

    /// A sphere cut along its equator: two coloured fragments, one crack line per visible
    /// broken bond, every visible cell a polygon.
    #[test]
    fn a_cut_sphere_shows_two_fragments_and_its_crack() {
        let mesh = Mesh::generate(800, 1.0, Placement::PoissonDisk, 0.5, 2).unwrap();
        let broken: Vec<u32> = (0..mesh.bonds.len() as u32)
            .filter(|&b| {
                let [i, j] = mesh.bonds[b as usize];
                (mesh.positions[i as usize][2] > 0.0) != (mesh.positions[j as usize][2] > 0.0)
            })
            .collect();
        let mut intact = vec![true; mesh.bonds.len()];
        for &b in &broken {
            intact[b as usize] = false;
        }
        let labels = label_fragments(mesh.n_nodes(), &mesh.bonds, &intact);
        let (north, south) = (
            labels[0],
            *labels.iter().find(|&&l| l != labels[0]).unwrap(),
        );
        let svg = Figure3 {
            mesh: &mesh,
            labels: &labels,
            broken: &broken,
            largest: north,
            caption: "cut <test>",
        }
        .svg();
        assert!(svg.starts_with("<svg") && svg.ends_with("</svg>"));
        // Both hemisphere views together show every cell once.
        assert_eq!(svg.matches("<polygon").count(), mesh.n_nodes());
        let fills: std::collections::HashSet<&str> = svg
            .split(r#"<polygon fill=""#)
            .skip(1)
            .map(|p| p.split('"').next().unwrap())
            .collect();
        // The largest in the page's grey, the other in its palette colour.
        let want = [north, south].map(|id| hex(fragment_colour(id, north)));
        assert_eq!(
            fills,
            want.iter().map(String::as_str).collect(),
            "two fragments, two colours"
        );
        assert_eq!(want[0], hex(shellfrag_palette::LARGEST_COLOUR));
        assert!(
            svg.matches('M').count() > broken.len() / 2,
            "the crack is drawn"
        );
        assert!(svg.contains("cut &lt;test&gt;"));
    }
}
