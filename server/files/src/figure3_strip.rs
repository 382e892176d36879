//! Figure 3 at chosen times, for a poster: a strip of the front hemisphere's projection at each
//! time, the fragments of that moment in colour, the cracks of the panels before in black and
//! the cracks born since the panel before in red. The states come from the break log (the
//! bonds broken by each time, and the fragments they cut), so the run keeps no extra frames.

use crate::figure3::{escape, front, voronoi_cells, Figure3, Projection, MARGIN, VIEW};
use shellfrag_palette::hex;
use sim_core::fragments::label_fragments;
use sim_core::{BrokenBond, Mesh, Simulation};
use std::fmt::Write;

/// Red of the cracks born since the panel before.
const NEW_CRACK: &str = "#d7191c";

/// The strip's inputs: the mesh at rest, the node masses, the break log (times in s), the
/// panels' times in R/c (ascending) and the run's R/c in s.
pub struct Figure3Strip<'a> {
    pub mesh: &'a Mesh,
    pub mass: &'a [f64],
    pub log: &'a [BrokenBond],
    pub times: &'a [f64],
    pub transit_time: f64,
    pub caption: &'a str,
}

/// Checks `--figure3-at`'s times (R/c): each finite and > 0, ascending, at most 12.
pub fn check_times(times: &[f64]) -> Result<(), String> {
    if times.is_empty() || times.len() > 12 {
        return Err(format!("give 1 to 12 times, got {}", times.len()));
    }
    if let Some(t) = times.iter().find(|t| !(t.is_finite() && **t > 0.0)) {
        return Err(format!("each time must be a number > 0 (R/c), got {t}"));
    }
    if times.windows(2).any(|w| w[1] <= w[0]) {
        return Err("the times must be ascending".into());
    }
    Ok(())
}

impl Figure3Strip<'_> {
    /// The SVG text.
    pub fn svg(&self) -> String {
        let mesh = self.mesh;
        let cells = voronoi_cells(mesh);
        let panels = self.times.len().max(1) as f64;
        let width = panels * (VIEW + MARGIN) + MARGIN;
        let height = VIEW + 2.0 * MARGIN + 48.0;
        let mut s = String::with_capacity(48 * mesh.n_nodes() * self.times.len());
        let _ = write!(
            s,
            r##"<svg xmlns="http://www.w3.org/2000/svg" width="{width:.0}" height="{height:.0}" viewBox="0 0 {width:.0} {height:.0}" font-family="sans-serif" font-size="15"><rect width="100%" height="100%" fill="#ffffff"/>"##
        );
        let mut before = 0;
        for (k, &t) in self.times.iter().enumerate() {
            let upto = self
                .log
                .partition_point(|b| b.time <= t * self.transit_time);
            let broken: Vec<u32> = self.log[..upto].iter().map(|b| b.bond).collect();
            let mut intact = vec![true; mesh.bonds.len()];
            for &b in &broken {
                intact[b as usize] = false;
            }
            let labels = label_fragments(mesh.n_nodes(), &mesh.bonds, &intact);
            let (size, largest) = self.sizes(&labels);
            let panel = Figure3 {
                mesh,
                labels: &labels,
                broken: &broken,
                largest,
                caption: "",
            };
            let ox = MARGIN + k as f64 * (VIEW + MARGIN);
            let p = Projection::new(front(), mesh.radius, ox, MARGIN + 24.0);
            let _ = write!(
                s,
                r##"<text x="{:.1}" y="{:.0}" text-anchor="middle">t = {t} R/c: {} new broken bonds</text><circle cx="{:.1}" cy="{:.1}" r="{:.1}" fill="#f4f4f4" stroke="#888" stroke-width="0.8"/>"##,
                ox + VIEW / 2.0,
                MARGIN + 12.0,
                upto - before,
                ox + VIEW / 2.0,
                MARGIN + 24.0 + VIEW / 2.0,
                VIEW / 2.0
            );
            panel.draw_cells(&mut s, &p, &cells, &size);
            panel.draw_cracks(&mut s, &p, &broken[..before], &hex([0, 0, 0]), 1.1);
            panel.draw_cracks(&mut s, &p, &broken[before..], NEW_CRACK, 2.2);
            before = upto;
        }
        let _ = write!(
            s,
            r##"<text x="{MARGIN}" y="{:.0}">{} (front hemisphere; red: cracks born since the panel before)</text></svg>"##,
            height - 10.0,
            escape(self.caption)
        );
        s
    }

    /// Nodes per fragment id, and the heaviest fragment's id.
    fn sizes(&self, labels: &[u32]) -> (Vec<u32>, u32) {
        let mut size = vec![0u32; labels.len()];
        let mut mass = vec![0.0f64; labels.len()];
        for (i, &l) in labels.iter().enumerate() {
            size[l as usize] += 1;
            mass[l as usize] += self.mass[i];
        }
        let largest =
            (0..labels.len()).fold(0, |best, f| if mass[f] > mass[best] { f } else { best });
        (size, largest as u32)
    }
}

/// The strip of a finished run at `times` (R/c).
pub fn run_strip(sim: &Simulation, times: &[f64], caption: &str) -> String {
    Figure3Strip {
        mesh: sim.mesh(),
        mass: &sim.model.mass,
        log: sim.broken_log(),
        times,
        transit_time: sim.cfg.natural_units().transit_time,
        caption,
    }
    .svg()
}

#[cfg(test)]
mod tests {
    use super::*;
    use sim_core::Placement;

    /// Two cuts, along the equator at t = 1 and along a meridian at t = 3: the panel at 2 shows
    /// the first cut new (red), the panel at 4 the second new and the first old (black).
    #[test]
    fn each_panel_shows_the_cracks_born_since_the_one_before_in_red() {
        let mesh = Mesh::generate(800, 1.0, Placement::PoissonDisk, 0.5, 2).unwrap();
        let across = |axis: usize| -> Vec<u32> {
            (0..mesh.bonds.len() as u32)
                .filter(|&b| {
                    let [i, j] = mesh.bonds[b as usize];
                    let (p, q) = (mesh.positions[i as usize], mesh.positions[j as usize]);
                    (p[axis] > 0.0) != (q[axis] > 0.0)
                })
                .collect()
        };
        let equator = across(2);
        let meridian: Vec<u32> = across(0)
            .into_iter()
            .filter(|b| !equator.contains(b))
            .collect();
        let log: Vec<BrokenBond> = equator
            .iter()
            .map(|&b| (b, 1.0))
            .chain(meridian.iter().map(|&b| (b, 3.0)))
            .map(|(bond, time)| BrokenBond {
                bond,
                time,
                step: time as u64,
            })
            .collect();
        let mass = vec![1.0; mesh.n_nodes()];
        let strip = |times: &[f64]| {
            Figure3Strip {
                mesh: &mesh,
                mass: &mass,
                log: &log,
                times,
                transit_time: 1.0,
                caption: "two cuts",
            }
            .svg()
        };
        let svg = strip(&[2.0, 4.0]);
        assert!(svg.starts_with("<svg") && svg.ends_with("</svg>"));
        // Per panel the front hemisphere's cells: about half the nodes each.
        let cells = svg.matches("<polygon").count();
        assert!((cells as f64 - mesh.n_nodes() as f64).abs() < 0.1 * mesh.n_nodes() as f64);
        let segments = |path: &str| path.matches('M').count();
        let paths: Vec<&str> = svg.split("<path ").skip(1).collect();
        assert_eq!(paths.len(), 4, "old and new cracks per panel");
        let red = |k: usize| paths[k].contains(NEW_CRACK);
        assert!(!red(0) && red(1) && !red(2) && red(3));
        assert_eq!(
            segments(paths[0]),
            0,
            "nothing broke before the first panel"
        );
        assert!(segments(paths[1]) > equator.len() / 4, "the equator, new");
        assert_eq!(
            segments(paths[2]),
            segments(paths[1]),
            "the equator, now old"
        );
        assert!(segments(paths[3]) > meridian.len() / 4, "the meridian, new");
        assert!(svg.contains(&format!("{} new broken bonds", meridian.len())));
        // Four quarters at t = 4: more colours than the two halves at t = 2.
        let fills = |panel: &str| {
            panel
                .split(r#"<polygon fill=""#)
                .skip(1)
                .map(|p| p.split('"').next().unwrap().to_string())
                .collect::<std::collections::HashSet<_>>()
                .len()
        };
        let second = svg.find("t = 4 R/c").unwrap();
        assert_eq!(fills(&svg[..second]), 2);
        assert_eq!(fills(&svg[second..]), 4);
        assert!(check_times(&[1.0, 2.0, 4.0, 8.0]).is_ok());
        assert!(check_times(&[2.0, 1.0]).unwrap_err().contains("ascending"));
        assert!(check_times(&[0.0]).unwrap_err().contains("> 0"));
        assert!(check_times(&[]).is_err());
    }
}
