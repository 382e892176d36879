//! The topology message (type 1), byte by byte after docs/protocol.md.

use super::read::{f32s, f64_at, u16_at, u32_at, u32s, PROTOCOL_VERSION};

/// One entry of the topology's scalar table.
#[derive(Debug, Clone, PartialEq)]
pub struct ScalarEntry {
    pub name: String,
    /// Whether its values are whole numbers.
    pub integer: bool,
}

#[derive(Debug, Clone)]
pub struct Topology {
    /// The scalars every frame carries, in their order (the scalar table).
    pub scalars: Vec<ScalarEntry>,
    pub n: usize,
    pub bonds: Vec<[u32; 2]>,
    pub triangles: Vec<[u32; 3]>,
    pub radius: f64,
    pub dt: f64,
    pub max_time: f64,
    pub transit_time: f64,
    pub positions: Vec<f32>,
    pub masses: Vec<f32>,
    pub cracks: Vec<f32>,
    /// The plate of a plate throw (flag bit 1).
    pub plate: Option<Plate>,
}

/// The plate block of the header: the plane through `centre` with unit `normal`, and the
/// half-width of the square viewers draw around `centre`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plate {
    pub centre: [f64; 3],
    pub normal: [f64; 3],
    pub half_width: f64,
}

/// Topology flag bit 0: compact (no bond list, no crack segments; derived from the triangles).
pub const TOPOLOGY_COMPACT: u16 = 1;
/// Topology flag bit 1: the header's plate block holds a plate (else it is zeros).
pub const TOPOLOGY_PLATE: u16 = 2;

/// Offset of the plate block, and of the scalar table after it.
const PLATE_BLOCK: usize = 48;
const HEADER: usize = PLATE_BLOCK + 56;

pub fn decode_topology(b: &[u8]) -> Result<Topology, String> {
    if b.len() < HEADER + 8 {
        return Err(format!(
            "topology: {} bytes, header needs {}",
            b.len(),
            HEADER + 8
        ));
    }
    let flags = u16_at(b, 2);
    let known = TOPOLOGY_COMPACT | TOPOLOGY_PLATE;
    if b[0] != 1 || b[1] != PROTOCOL_VERSION || flags & !known != 0 {
        return Err(format!("topology: bad type/version/flags {:?}", &b[..4]));
    }
    let compact = flags & TOPOLOGY_COMPACT != 0;
    let plate = decode_plate(b, flags & TOPOLOGY_PLATE != 0)?;
    let n = u32_at(b, 4) as usize;
    let nb = u32_at(b, 8) as usize;
    let nt = u32_at(b, 12) as usize;
    let (scalars, table_len) = decode_scalar_table(b)?;
    let want = match compact {
        false => table_len + 4 * (3 * n + n + 2 * nb + 3 * nt + 6 * nb),
        true => table_len + 4 * (3 * n + n + 3 * nt),
    };
    if b.len() != HEADER + want {
        return Err(format!(
            "topology: {} bytes, expected {}",
            b.len(),
            HEADER + want
        ));
    }
    let mut o = HEADER + table_len;
    let positions = f32s(b, o, 3 * n);
    o += 12 * n;
    let masses = f32s(b, o, n);
    o += 4 * n;
    let bl = if compact {
        Vec::new()
    } else {
        u32s(b, o, 2 * nb)
    };
    o += bl.len() * 4;
    let tl = u32s(b, o, 3 * nt);
    o += 12 * nt;
    let triangles: Vec<[u32; 3]> = tl.chunks(3).map(|c| [c[0], c[1], c[2]]).collect();
    if triangles.iter().flatten().any(|&v| v as usize >= n) {
        return Err("topology: triangle corner out of range".into());
    }
    let radius = f64_at(b, 16);
    let (bonds, cracks) = if compact {
        let (bonds, cracks) = derive_bonds_and_cracks(&triangles, &positions, radius)?;
        if bonds.len() != nb {
            return Err(format!("topology: {} edges, B = {nb}", bonds.len()));
        }
        (bonds, cracks)
    } else {
        let bonds: Vec<[u32; 2]> = bl.chunks(2).map(|c| [c[0], c[1]]).collect();
        (bonds, f32s(b, o, 6 * nb))
    };
    for (k, &[i, j]) in bonds.iter().enumerate() {
        if i >= j || j as usize >= n {
            return Err(format!("topology: bond {k} = ({i}, {j}) with N = {n}"));
        }
    }
    if masses.iter().any(|m| !(m.is_finite() && *m > 0.0)) {
        return Err("topology: a node mass is not positive".into());
    }
    Ok(Topology {
        scalars,
        n,
        bonds,
        triangles,
        radius,
        dt: f64_at(b, 24),
        max_time: f64_at(b, 32),
        transit_time: f64_at(b, 40),
        positions,
        masses,
        cracks,
        plate,
    })
}

/// The plate block: with the flag a finite centre, a unit normal and a positive half-width;
/// without it all zeros.
fn decode_plate(b: &[u8], flagged: bool) -> Result<Option<Plate>, String> {
    let x: Vec<f64> = (0..7).map(|k| f64_at(b, PLATE_BLOCK + 8 * k)).collect();
    if !flagged {
        return match x.iter().all(|&v| v == 0.0) {
            true => Ok(None),
            false => Err(format!("topology: no plate flag but a plate block {x:?}")),
        };
    }
    let plate = Plate {
        centre: [x[0], x[1], x[2]],
        normal: [x[3], x[4], x[5]],
        half_width: x[6],
    };
    let length = plate.normal.iter().map(|v| v * v).sum::<f64>().sqrt();
    let finite = x.iter().all(|v| v.is_finite());
    if !finite || (length - 1.0).abs() > 1e-12 || plate.half_width <= 0.0 {
        return Err(format!("topology: bad plate block {plate:?}"));
    }
    Ok(Some(plate))
}

/// The scalar table after the header: the S scalars, in order, and the section's length (8 + L
/// rounded up to a multiple of 4). Every entry must have a name, a label, a group and the
/// integer flag.
fn decode_scalar_table(b: &[u8]) -> Result<(Vec<ScalarEntry>, usize), String> {
    let (count, len) = (u32_at(b, HEADER) as usize, u32_at(b, HEADER + 4) as usize);
    let end = HEADER + 8 + len;
    let section = 8 + len.next_multiple_of(4);
    let text = b
        .get(HEADER + 8..end)
        .ok_or("topology: scalar table cut short")?;
    if b.get(end..HEADER + section)
        .is_none_or(|p| p.iter().any(|&z| z != 0))
    {
        return Err("topology: scalar table padding missing or not zero".into());
    }
    let table: serde_json::Value =
        serde_json::from_slice(text).map_err(|e| format!("topology: scalar table: {e}"))?;
    let entries = table
        .as_array()
        .ok_or("topology: scalar table is not an array")?;
    if entries.len() != count {
        return Err(format!(
            "topology: S = {count}, table has {}",
            entries.len()
        ));
    }
    let mut names = Vec::with_capacity(count);
    for e in entries {
        let (Some(name), Some(_), Some(_), Some(integer)) = (
            e["name"].as_str(),
            e["label"].as_str(),
            e["group"].as_str(),
            e["integer"].as_bool(),
        ) else {
            return Err(format!("topology: scalar table entry {e}"));
        };
        names.push(ScalarEntry {
            name: name.to_string(),
            integer,
        });
    }
    Ok((names, section))
}

/// What a compact topology leaves out, as docs/protocol.md derives it: the bonds are the
/// triangle edges (i, j), i < j, ascending; a bond's crack segment runs from the circumcentre
/// of the triangle left of i -> j to that of the one left of j -> i, the circumcentre of the
/// triangle (a, b, c) being R unit((b - a) x (c - a)) of the corners' unit vectors.
pub fn derive_bonds_and_cracks(
    triangles: &[[u32; 3]],
    positions: &[f32],
    radius: f64,
) -> Result<(Vec<[u32; 2]>, Vec<f32>), String> {
    use std::collections::HashMap;
    // Directed edge a -> b with the triangle on its left.
    let mut left: HashMap<(u32, u32), usize> = HashMap::with_capacity(3 * triangles.len());
    for (t, c) in triangles.iter().enumerate() {
        for k in 0..3 {
            if left.insert((c[k], c[(k + 1) % 3]), t).is_some() {
                return Err(format!(
                    "topology: edge {} -> {} twice",
                    c[k],
                    c[(k + 1) % 3]
                ));
            }
        }
    }
    let mut bonds: Vec<[u32; 2]> = left
        .keys()
        .filter(|e| e.0 < e.1)
        .map(|e| [e.0, e.1])
        .collect();
    bonds.sort_unstable();
    let unit = |i: u32| {
        let p = [0, 1, 2].map(|a| positions[3 * i as usize + a] as f64);
        let r = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        p.map(|x| x / r)
    };
    let circumcentre = |t: usize| {
        let [a, b, c] = triangles[t].map(unit);
        let (u, w) = (
            [0, 1, 2].map(|k| b[k] - a[k]),
            [0, 1, 2].map(|k| c[k] - a[k]),
        );
        let x = [
            u[1] * w[2] - u[2] * w[1],
            u[2] * w[0] - u[0] * w[2],
            u[0] * w[1] - u[1] * w[0],
        ];
        let r = (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
        x.map(|x| (radius * x / r) as f32)
    };
    let mut cracks = Vec::with_capacity(6 * bonds.len());
    for &[i, j] in &bonds {
        let twin = left
            .get(&(j, i))
            .ok_or_else(|| format!("topology: edge {i} -> {j} has no twin"))?;
        cracks.extend(circumcentre(left[&(i, j)]));
        cracks.extend(circumcentre(*twin));
    }
    Ok((bonds, cracks))
}
