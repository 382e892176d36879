//! Extended XYZ frames (the format of QUIP/libAtoms, read by OVITO and ASE), all frames of a
//! run back to back in one file. Each frame: the node count; a comment line of key=value
//! pairs, `Properties=species:S:1:pos:R:3:velo:R:3:mass:R:1:fragment:I:1` (the column names
//! OVITO maps to Particle Type, Position, Velocity and Mass, and a user property `fragment`),
//! `Time` (R/c), `time_s` (s), `step` and `pbc="F F F"` with no `Lattice` (the shell is not
//! periodic; a reader takes the bounding box); then one line per node: species `X`, position,
//! velocity, mass and fragment id, numbers in Rust's shortest round-trip form.

use super::nodes::FrameNodes;
use std::io::{self, Write};

/// The column layout of every frame.
pub const PROPERTIES: &str = "species:S:1:pos:R:3:velo:R:3:mass:R:1:fragment:I:1";

/// What the comment line of a frame says about it.
pub struct FrameHeader {
    /// R/c.
    pub time: f64,
    /// Seconds.
    pub time_s: f64,
    pub step: u64,
}

/// Appends one frame.
pub fn write_frame(w: &mut dyn Write, header: &FrameHeader, nodes: &FrameNodes) -> io::Result<()> {
    writeln!(w, "{}", nodes.len())?;
    writeln!(
        w,
        "Properties={PROPERTIES} Time={:e} time_s={:e} step={} pbc=\"F F F\"",
        header.time, header.time_s, header.step
    )?;
    for i in 0..nodes.len() {
        let [x, y, z] = nodes.positions[i];
        let [vx, vy, vz] = nodes.velocities[i];
        writeln!(
            w,
            "X {x:e} {y:e} {z:e} {vx:e} {vy:e} {vz:e} {:e} {}",
            nodes.mass[i], nodes.fragment_ids[i]
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_frame_is_count_header_and_one_line_per_node() {
        let nodes = FrameNodes {
            positions: &[[1.0, -0.5, 0.25], [0.0, 1e-20, 3.0]],
            velocities: &[[0.1, 0.2, 0.3], [-1.0, 0.0, 2.5]],
            fragment_ids: &[0, 1],
            mass: &[0.5, 0.75],
        };
        let header = FrameHeader {
            time: 1.5,
            time_s: 3e-3,
            step: 42,
        };
        let mut out = Vec::new();
        write_frame(&mut out, &header, &nodes).unwrap();
        let text = String::from_utf8(out).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 4);
        assert_eq!(lines[0], "2");
        assert!(lines[1].starts_with(&format!("Properties={PROPERTIES} Time=1.5e0 ")));
        assert!(lines[1].contains(" step=42 ") && lines[1].ends_with("pbc=\"F F F\""));
        let cells: Vec<&str> = lines[3].split(' ').collect();
        assert_eq!(cells.len(), 1 + 3 + 3 + 1 + 1, "the columns of PROPERTIES");
        let back: Vec<f64> = cells[1..8].iter().map(|c| c.parse().unwrap()).collect();
        assert_eq!(back, [0.0, 1e-20, 3.0, -1.0, 0.0, 2.5, 0.75]);
        assert_eq!(cells[8], "1");
    }
}
