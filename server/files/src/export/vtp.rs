//! VTK XML PolyData (.vtp) frames and their ParaView collection (.pvd), after VTK's "VTK File
//! Formats" (the XML formats): ASCII data arrays, numbers in Rust's shortest round-trip form,
//! so a reader gets the f64 values back exactly.
//!
//! A frame has one point per node (Float64 `Points`) with the point data `velocity` (3
//! components), `fragment` (Int64) and `mass`; one vertex cell per node (so that every
//! representation shows the nodes) and one line cell per bond broken so far, between the
//! bond's two nodes, in breaking order. The cell data `bond` is the bond's index for a line
//! cell and -1 for a vertex cell (VTK orders a PolyData's cells verts first, then lines). The
//! field data `TimeValue` is the frame's time in R/c, as in the collection.

use super::nodes::FrameNodes;
use sim_core::BrokenBond;
use std::io::{self, Write};

/// The components of 3-vectors in order.
fn flat(v: &[[f64; 3]]) -> impl Iterator<Item = f64> + '_ {
    v.iter().flatten().copied()
}

/// Writes one `<DataArray>` of `values` (`components` per tuple), six values a line.
fn data_array<T: std::fmt::LowerExp>(
    w: &mut dyn Write,
    kind: &str,
    name: Option<&str>,
    components: usize,
    values: impl Iterator<Item = T>,
) -> io::Result<()> {
    write!(w, "        <DataArray type=\"{kind}\"")?;
    if let Some(n) = name {
        write!(w, " Name=\"{n}\"")?;
    }
    writeln!(w, " NumberOfComponents=\"{components}\" format=\"ascii\">")?;
    write_values(w, values, |w, v| write!(w, "{v:e}"))?;
    writeln!(w, "        </DataArray>")
}

/// An integer `<DataArray>` (Int64).
fn int_array(w: &mut dyn Write, name: &str, values: impl Iterator<Item = i64>) -> io::Result<()> {
    writeln!(
        w,
        "        <DataArray type=\"Int64\" Name=\"{name}\" format=\"ascii\">"
    )?;
    write_values(w, values, |w, v| write!(w, "{v}"))?;
    writeln!(w, "        </DataArray>")
}

fn write_values<T>(
    w: &mut dyn Write,
    values: impl Iterator<Item = T>,
    one: impl Fn(&mut dyn Write, T) -> io::Result<()>,
) -> io::Result<()> {
    for (k, v) in values.enumerate() {
        w.write_all(if k % 6 == 0 { b"          " } else { b" " })?;
        one(w, v)?;
        if k % 6 == 5 {
            w.write_all(b"\n")?;
        }
    }
    w.write_all(b"\n")
}

/// Writes the frame at `time` (R/c): the nodes and the line cells of `broken`.
pub fn write_frame(
    w: &mut dyn Write,
    time: f64,
    nodes: &FrameNodes,
    bonds: &[[u32; 2]],
    broken: &[BrokenBond],
) -> io::Result<()> {
    let (n, lines) = (nodes.len(), broken.len());
    writeln!(w, "<?xml version=\"1.0\"?>")?;
    writeln!(
        w,
        "<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\">"
    )?;
    writeln!(w, "  <PolyData>")?;
    writeln!(w, "    <FieldData>")?;
    writeln!(
        w,
        "      <DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" format=\"ascii\">{time:e}</DataArray>"
    )?;
    writeln!(w, "    </FieldData>")?;
    writeln!(
        w,
        "    <Piece NumberOfPoints=\"{n}\" NumberOfVerts=\"{n}\" NumberOfLines=\"{lines}\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">"
    )?;
    writeln!(
        w,
        "      <PointData Scalars=\"fragment\" Vectors=\"velocity\">"
    )?;
    data_array(w, "Float64", Some("velocity"), 3, flat(nodes.velocities))?;
    int_array(
        w,
        "fragment",
        nodes.fragment_ids.iter().map(|&i| i64::from(i)),
    )?;
    data_array(w, "Float64", Some("mass"), 1, nodes.mass.iter().copied())?;
    writeln!(w, "      </PointData>")?;
    writeln!(w, "      <CellData Scalars=\"bond\">")?;
    let bond_of = |b: &BrokenBond| i64::from(b.bond);
    int_array(
        w,
        "bond",
        std::iter::repeat_n(-1, n).chain(broken.iter().map(bond_of)),
    )?;
    writeln!(w, "      </CellData>")?;
    writeln!(w, "      <Points>")?;
    data_array(w, "Float64", None, 3, flat(nodes.positions))?;
    writeln!(w, "      </Points>")?;
    writeln!(w, "      <Verts>")?;
    int_array(w, "connectivity", 0..n as i64)?;
    int_array(w, "offsets", 1..=n as i64)?;
    writeln!(w, "      </Verts>")?;
    writeln!(w, "      <Lines>")?;
    let ends = broken
        .iter()
        .flat_map(|b| bonds[b.bond as usize])
        .map(i64::from);
    int_array(w, "connectivity", ends)?;
    int_array(w, "offsets", (1..=lines as i64).map(|k| 2 * k))?;
    writeln!(w, "      </Lines>")?;
    writeln!(w, "    </Piece>")?;
    writeln!(w, "  </PolyData>")?;
    writeln!(w, "</VTKFile>")
}

/// Writes the collection (.pvd) of `frames`: (time in R/c, file name relative to it).
pub fn write_collection(w: &mut dyn Write, frames: &[(f64, String)]) -> io::Result<()> {
    writeln!(w, "<?xml version=\"1.0\"?>")?;
    writeln!(
        w,
        "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">"
    )?;
    writeln!(w, "  <Collection>")?;
    for (t, file) in frames {
        writeln!(
            w,
            "    <DataSet timestep=\"{t:e}\" group=\"\" part=\"0\" file=\"{file}\"/>"
        )?;
    }
    writeln!(w, "  </Collection>")?;
    writeln!(w, "</VTKFile>")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Three nodes, the bond 1-2 broken: three vertex cells, one line cell between nodes 1 and
    /// 2 with its bond index, every array as long as its cells or points.
    #[test]
    fn a_frame_has_vertex_cells_and_the_broken_bonds_as_lines() {
        let nodes = FrameNodes {
            positions: &[[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            velocities: &[[0.0; 3]; 3],
            fragment_ids: &[0, 0, 2],
            mass: &[1.0, 2.0, 3.0],
        };
        let bonds = [[0, 1], [1, 2], [0, 2]];
        let broken = [BrokenBond {
            bond: 1,
            step: 7,
            time: 0.5,
        }];
        let mut out = Vec::new();
        write_frame(&mut out, 0.25, &nodes, &bonds, &broken).unwrap();
        let text = String::from_utf8(out).unwrap();
        assert!(text.contains("NumberOfPoints=\"3\" NumberOfVerts=\"3\" NumberOfLines=\"1\""));
        assert!(text.contains(">2.5e-1</DataArray>"), "TimeValue");
        let array = |name: &str, nth: usize| -> Vec<String> {
            let tag = format!("Name=\"{name}\" format=\"ascii\">\n");
            let start = text.match_indices(&tag).nth(nth).unwrap().0 + tag.len();
            let end = start + text[start..].find("</DataArray>").unwrap();
            text[start..end]
                .split_whitespace()
                .map(str::to_string)
                .collect()
        };
        assert_eq!(array("bond", 0), ["-1", "-1", "-1", "1"]);
        assert_eq!(array("connectivity", 1), ["1", "2"], "the line's nodes");
        assert_eq!(array("offsets", 1), ["2"]);
        assert_eq!(array("fragment", 0), ["0", "0", "2"]);
        let mut col = Vec::new();
        let frames = [
            (0.0, crate::export::vtp_file(0)),
            (0.5, crate::export::vtp_file(1)),
        ];
        write_collection(&mut col, &frames).unwrap();
        let col = String::from_utf8(col).unwrap();
        assert!(col.contains("timestep=\"5e-1\" group=\"\" part=\"0\" file=\"shell_00001.vtp\""));
    }
}
