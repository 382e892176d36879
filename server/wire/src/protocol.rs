//! The binary messages of the live stream, byte for byte as docs/protocol.md specifies them
//! (little-endian, every section 4-byte aligned).
//!
//! The scalars a frame carries follow [`Scalars::FIELDS`]: the topology message lists that
//! table once (as JSON: name, label, group, integer), every frame carries the values in its
//! order, so a scalar added to the table reaches every client without a change here.

use sim_core::{Scalars, Topology, PLATE_DRAWN_HALF_WIDTH};

/// Version 3: the topology carries the plate of a plate throw (version 2: the scalar table in
/// the topology, the frame's scalars in its order).
pub const PROTOCOL_VERSION: u8 = 3;
pub const MSG_TOPOLOGY: u8 = 1;
pub const MSG_FRAME: u8 = 2;

pub const FLAG_POSITIONS: u16 = 1;
pub const FLAG_FRAGMENT_IDS: u16 = 2;
pub const FLAG_KEY: u16 = 4;
pub const FLAG_FINAL: u16 = 8;
/// Positions as 16-bit codes in the frame's bounding box (asked for with `?positions=q16`).
pub const FLAG_Q16: u16 = 16;
/// Fragment ids as (node, id) pairs of the nodes that changed (asked for with `?ids=delta`).
pub const FLAG_IDS_DELTA: u16 = 32;
/// With `FLAG_Q16`: the codes as i8 changes against the client's frame before (asked for with
/// `?positions=q16changes`).
pub const FLAG_Q16_CHANGES: u16 = 64;
/// With `FLAG_Q16`: the codes as 4-bit residuals against the client's frame before and that
/// frame's changes (sent to clients that asked for `?positions=q16changes`).
pub const FLAG_Q16_RESIDUALS: u16 = 128;

/// Topology flag: the compact topology, without the bond list and the crack segments, which a
/// client derives from the triangles (asked for with `?topology=compact`).
pub const TOPOLOGY_COMPACT: u16 = 1;
/// Topology flag: the run throws the shell at a plate, which the header's plate block holds
/// (without it the block is zeros).
pub const TOPOLOGY_PLATE: u16 = 2;

/// Size of the frame header before the scalars.
pub const FRAME_FIXED: usize = 40;
/// Offset of the plate block in the topology header: centre (f64 x 3), normal (f64 x 3),
/// half-width (f64).
pub const TOPOLOGY_PLATE_BLOCK: usize = 48;
/// Size of the fixed topology header, the plate block included (the scalar table follows).
pub const TOPOLOGY_HEADER: usize = TOPOLOGY_PLATE_BLOCK + 56;

/// Size of the frame header with the scalars: 40 + 8 S.
pub fn frame_header_len() -> usize {
    FRAME_FIXED + 8 * Scalars::FIELDS.len()
}

/// The topology's scalar table section: S (u32), the length L of the table's JSON (u32), the
/// JSON, zero padding to a multiple of 4.
fn scalar_table() -> Vec<u8> {
    let json = serde_json::to_vec(&Scalars::FIELDS).expect("the scalar table serialises");
    let mut out = Vec::with_capacity(8 + json.len() + 3);
    out.extend_from_slice(&(Scalars::FIELDS.len() as u32).to_le_bytes());
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(&json);
    out.resize(out.len().next_multiple_of(4), 0);
    out
}

pub(crate) fn put_f32s(out: &mut Vec<u8>, xs: impl Iterator<Item = f32>) {
    for x in xs {
        out.extend_from_slice(&x.to_le_bytes());
    }
}

fn put_u32s(out: &mut Vec<u8>, xs: impl Iterator<Item = u32>) {
    for x in xs {
        out.extend_from_slice(&x.to_le_bytes());
    }
}

/// The plate block of the topology header and its flag: the plane's point under the shell's
/// start centre (the origin), its unit normal (toward the shell) and the half-width of the
/// square viewers draw; zeros and no flag without a plate.
fn plate_block(t: &Topology) -> (u16, [f64; 7]) {
    match t.plate_height {
        Some(z) => {
            let w = PLATE_DRAWN_HALF_WIDTH * t.mesh.radius;
            (TOPOLOGY_PLATE, [0.0, 0.0, z, 0.0, 0.0, 1.0, w])
        }
        None => (0, [0.0; 7]),
    }
}

/// The topology message (type 1).
pub fn encode_topology(t: &Topology) -> Vec<u8> {
    let m = t.mesh;
    let n = m.positions.len();
    let b = m.bonds.len();
    let tri = m.triangles.len();
    let table = scalar_table();
    let size = TOPOLOGY_HEADER + table.len() + 4 * (3 * n + n + 2 * b + 3 * tri + 6 * b);
    let mut out = Vec::with_capacity(size);
    let (flags, plate) = plate_block(t);
    out.push(MSG_TOPOLOGY);
    out.push(PROTOCOL_VERSION);
    out.extend_from_slice(&flags.to_le_bytes());
    out.extend_from_slice(&(n as u32).to_le_bytes());
    out.extend_from_slice(&(b as u32).to_le_bytes());
    out.extend_from_slice(&(tri as u32).to_le_bytes());
    out.extend_from_slice(&m.radius.to_le_bytes());
    out.extend_from_slice(&t.dt.to_le_bytes());
    out.extend_from_slice(&t.max_time.to_le_bytes());
    out.extend_from_slice(&t.transit_time.to_le_bytes());
    for x in plate {
        out.extend_from_slice(&x.to_le_bytes());
    }
    debug_assert_eq!(out.len(), TOPOLOGY_HEADER);
    out.extend_from_slice(&table);
    put_f32s(
        &mut out,
        m.positions.iter().flat_map(|p| p.map(|c| c as f32)),
    );
    put_f32s(
        &mut out,
        (0..n).map(|i| t.mass.get(i).copied().unwrap_or(0.0) as f32),
    );
    put_u32s(
        &mut out,
        m.bonds.iter().flat_map(|&[i, j]| [i.min(j), i.max(j)]),
    );
    put_u32s(&mut out, m.triangles.iter().flat_map(|t| *t));
    let zero = [0.0f64; 3];
    for bt in m.bond_triangles.iter().take(b) {
        let a = m.circumcentres.get(bt[0] as usize).unwrap_or(&zero);
        let c = m.circumcentres.get(bt[1] as usize).unwrap_or(&zero);
        put_f32s(&mut out, a.iter().chain(c.iter()).map(|&x| x as f32));
    }
    // A mesh without bond_triangles for some bonds still yields a well-formed message.
    for _ in m.bond_triangles.len()..b {
        put_f32s(&mut out, std::iter::repeat_n(0.0f32, 6));
    }
    debug_assert_eq!(out.len(), size);
    out
}

/// The compact topology (flag bit 0) of a full topology message: the header, the scalar
/// table, the positions, the masses and the triangles; the bonds (every triangle edge i < j,
/// ascending by (i, j)) and the crack segments (the circumcentres of a bond's two triangles)
/// follow from them, so this is 16 N + 12 T bytes after the table instead of 16 N + 32 B +
/// 12 T (4.0 instead of 13.6 MB at 10^5 nodes). `None` if `full` is not a well-formed full
/// topology.
pub fn compact_topology(full: &[u8]) -> Option<Vec<u8>> {
    let u32_at = |o: usize| Some(u32::from_le_bytes(full.get(o..o + 4)?.try_into().ok()?) as usize);
    let (n, b, t) = (u32_at(4)?, u32_at(8)?, u32_at(12)?);
    let table_end = TOPOLOGY_HEADER + 8 + u32_at(TOPOLOGY_HEADER + 4)?.next_multiple_of(4);
    let nodes = table_end + 16 * n;
    let triangles = nodes + 8 * b;
    let end = triangles + 12 * t;
    let flags = u16::from_le_bytes([*full.get(2)?, *full.get(3)?]);
    if full.first() != Some(&MSG_TOPOLOGY)
        || flags & !TOPOLOGY_PLATE != 0
        || full.len() != end + 24 * b
    {
        return None;
    }
    let mut out = Vec::with_capacity(nodes + 12 * t);
    out.extend_from_slice(&full[..nodes]);
    out[2..4].copy_from_slice(&(flags | TOPOLOGY_COMPACT).to_le_bytes());
    out.extend_from_slice(&full[triangles..end]);
    Some(out)
}

/// How a client wants positions (and the section a frame carries): the f32 default, 16-bit
/// codes (`?positions=q16`), or those codes as changes against the frame before
/// (`?positions=q16changes`; a frame without a base carries the q16 section).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PositionLayout {
    #[default]
    F32,
    Q16,
    Q16Changes,
    /// Not asked for: what a `Q16Changes` client gets when it has the changes of its frame
    /// before (residuals against constant velocity).
    Q16Residuals,
}

/// The fragment-id section of one frame.
#[derive(Clone, Copy)]
pub enum IdsSection<'a> {
    None,
    /// u32 LE per node (4 N bytes).
    Full(&'a [u8]),
    /// (node, id) u32 LE pairs of the nodes whose id changed (8 bytes each).
    Delta(&'a [u8]),
}

/// The state one frame carries, with its variable sections already encoded (once per
/// snapshot, shared by every client that gets the same layout).
pub struct FrameData<'a> {
    pub step: u64,
    pub time: f64,
    pub scalars: &'a Scalars,
    pub n_nodes: u32,
    /// The positions section in `layout`.
    pub positions: &'a [u8],
    pub layout: PositionLayout,
}

/// u32 LE bytes.
pub fn u32s_le(xs: &[u32]) -> Vec<u8> {
    let mut out = Vec::with_capacity(4 * xs.len());
    put_u32s(&mut out, xs.iter().copied());
    out
}

/// A frame message (type 2).
pub fn encode_frame(
    f: &FrameData,
    bonds: &[u32],
    ids: IdsSection,
    key_frame: bool,
    last: bool,
) -> Vec<u8> {
    let mut flags = FLAG_POSITIONS;
    let (ids, n_ids) = match ids {
        IdsSection::None => (&[][..], 0),
        IdsSection::Full(b) => {
            flags |= FLAG_FRAGMENT_IDS;
            (b, b.len() / 4)
        }
        IdsSection::Delta(b) => {
            flags |= FLAG_FRAGMENT_IDS | FLAG_IDS_DELTA;
            (b, b.len() / 8)
        }
    };
    match f.layout {
        PositionLayout::F32 => {}
        PositionLayout::Q16 => flags |= FLAG_Q16,
        PositionLayout::Q16Changes => flags |= FLAG_Q16 | FLAG_Q16_CHANGES,
        PositionLayout::Q16Residuals => flags |= FLAG_Q16 | FLAG_Q16_RESIDUALS,
    }
    if key_frame {
        flags |= FLAG_KEY;
    }
    if last {
        flags |= FLAG_FINAL;
    }
    let header = frame_header_len();
    let size = header + f.positions.len() + 4 * bonds.len() + ids.len();
    let mut out = Vec::with_capacity(size);
    out.push(MSG_FRAME);
    out.push(PROTOCOL_VERSION);
    out.extend_from_slice(&flags.to_le_bytes());
    out.extend_from_slice(&f.n_nodes.to_le_bytes());
    out.extend_from_slice(&f.step.to_le_bytes());
    out.extend_from_slice(&f.time.to_le_bytes());
    out.extend_from_slice(&(bonds.len() as u32).to_le_bytes());
    out.extend_from_slice(&(n_ids as u32).to_le_bytes());
    out.extend_from_slice(&(Scalars::FIELDS.len() as u32).to_le_bytes());
    out.extend_from_slice(&0u32.to_le_bytes());
    for x in f.scalars.values() {
        out.extend_from_slice(&x.to_le_bytes());
    }
    debug_assert_eq!(out.len(), header);
    out.extend_from_slice(f.positions);
    put_u32s(&mut out, bonds.iter().copied());
    out.extend_from_slice(ids);
    debug_assert_eq!(out.len(), size);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compact_topology_keeps_header_table_nodes_and_triangles_only() {
        // N = 1, B = 3, T = 2 (a made-up message: only the lengths matter here).
        let mut full = vec![MSG_TOPOLOGY, PROTOCOL_VERSION, 0, 0];
        for v in [1u32, 3, 2] {
            full.extend_from_slice(&v.to_le_bytes());
        }
        full.extend((16..TOPOLOGY_HEADER).map(|k| k as u8));
        full.extend_from_slice(&scalar_table());
        let nodes = full.len() + 16;
        full.extend((0..16 + 8 * 3 + 12 * 2 + 24 * 3).map(|k| (k % 251) as u8));
        let c = compact_topology(&full).expect("well-formed");
        assert_eq!(c.len(), nodes + 12 * 2);
        assert_eq!(u16::from_le_bytes([c[2], c[3]]), TOPOLOGY_COMPACT);
        assert_eq!(c[4..nodes], full[4..nodes]);
        assert_eq!(c[nodes..], full[nodes + 24..nodes + 24 + 24]);
        // Malformed input: no panic, no message.
        assert!(compact_topology(&full[..full.len() - 1]).is_none());
        assert!(compact_topology(&full[..10]).is_none());
        assert!(compact_topology(&c).is_none(), "already compact");
        // The plate flag is kept (the plate block is in the header, which is copied).
        full[2..4].copy_from_slice(&TOPOLOGY_PLATE.to_le_bytes());
        let c = compact_topology(&full).expect("well-formed");
        let flags = u16::from_le_bytes([c[2], c[3]]);
        assert_eq!(flags, TOPOLOGY_COMPACT | TOPOLOGY_PLATE);
        full[2..4].copy_from_slice(&4u16.to_le_bytes());
        assert!(compact_topology(&full).is_none(), "unknown flag");
    }

    fn f64s_at(b: &[u8], o: usize, n: usize) -> Vec<f64> {
        (0..n)
            .map(|k| f64::from_le_bytes(b[o + 8 * k..o + 8 * k + 8].try_into().unwrap()))
            .collect()
    }

    #[test]
    fn the_topology_carries_the_plate_of_a_plate_throw_only() {
        use sim_core::{Mesh, Placement};
        let mesh = Mesh::generate(200, 0.5, Placement::PoissonDisk, 0.5, 3).unwrap();
        let mass = vec![1.0; mesh.positions.len()];
        let topology = |plate_height| Topology {
            mesh: &mesh,
            mass: &mass,
            dt: 1e-3,
            max_time: 1.0,
            transit_time: 0.5,
            plate_height,
        };
        let plate = encode_topology(&topology(Some(-0.51)));
        assert_eq!(u16::from_le_bytes([plate[2], plate[3]]), TOPOLOGY_PLATE);
        let block = f64s_at(&plate, TOPOLOGY_PLATE_BLOCK, 7);
        // The plane z = -0.51 (normal +z), drawn 2 R = 1.0 to either side of the z axis.
        assert_eq!(block, [0.0, 0.0, -0.51, 0.0, 0.0, 1.0, 1.0]);
        let none = encode_topology(&topology(None));
        assert_eq!(none[2..4], [0, 0]);
        assert!(none[TOPOLOGY_PLATE_BLOCK..TOPOLOGY_HEADER]
            .iter()
            .all(|&z| z == 0));
        // Otherwise the same message; the scalar table starts after the header in both.
        assert_eq!(plate.len(), none.len());
        assert_eq!(plate[TOPOLOGY_HEADER..], none[TOPOLOGY_HEADER..]);
        let s = u32::from_le_bytes(
            none[TOPOLOGY_HEADER..TOPOLOGY_HEADER + 4]
                .try_into()
                .unwrap(),
        );
        assert_eq!(s as usize, Scalars::FIELDS.len());
    }

    #[test]
    fn the_topology_lists_the_scalars_and_frames_carry_them_in_that_order() {
        let table = scalar_table();
        let u32_at = |o: usize| u32::from_le_bytes(table[o..o + 4].try_into().unwrap()) as usize;
        let (count, len) = (u32_at(0), u32_at(4));
        assert_eq!(count, Scalars::FIELDS.len());
        assert_eq!(table.len() % 4, 0);
        assert!(table[8 + len..].iter().all(|&z| z == 0), "zero padding");
        let listed: serde_json::Value = serde_json::from_slice(&table[8..8 + len]).unwrap();
        let names: Vec<&str> = listed
            .as_array()
            .unwrap()
            .iter()
            .map(|f| f["name"].as_str().unwrap())
            .collect();
        let want: Vec<&str> = Scalars::FIELDS.iter().map(|f| f.name).collect();
        assert_eq!(names, want);
        assert_eq!(listed[4]["integer"], true, "{}", listed[4]);

        let scalars = Scalars {
            kinetic: 1.5,
            broken_bonds: 7,
            mean_radius: 0.25,
            ..Scalars::default()
        };
        let data = FrameData {
            step: 9,
            time: 0.125,
            scalars: &scalars,
            n_nodes: 0,
            positions: &[],
            layout: PositionLayout::F32,
        };
        let frame = encode_frame(&data, &[3], IdsSection::None, true, false);
        assert_eq!(frame.len(), frame_header_len() + 4);
        assert_eq!(frame[..2], [MSG_FRAME, PROTOCOL_VERSION]);
        let f64_at = |o: usize| f64::from_le_bytes(frame[o..o + 8].try_into().unwrap());
        assert_eq!(f64_at(16), 0.125);
        assert_eq!(frame[32..36], (want.len() as u32).to_le_bytes());
        for (k, v) in scalars.values().iter().enumerate() {
            assert_eq!(f64_at(FRAME_FIXED + 8 * k), *v, "{}", want[k]);
        }
    }
}
