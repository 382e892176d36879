//! The binary messages of the live stream, byte for byte as docs/protocol.md specifies them
//! (little-endian, every section 4-byte aligned).

use sim_core::{Scalars, Topology};

pub const PROTOCOL_VERSION: u8 = 1;
pub const MSG_TOPOLOGY: u8 = 1;
pub const MSG_FRAME: u8 = 2;

pub const FLAG_POSITIONS: u16 = 1;
pub const FLAG_FRAGMENT_IDS: u16 = 2;
pub const FLAG_KEY: u16 = 4;
pub const FLAG_FINAL: u16 = 8;

/// Size of the fixed frame header.
pub const FRAME_HEADER: usize = 104;
/// Size of the fixed topology header.
pub const TOPOLOGY_HEADER: usize = 48;

fn put_f32s(out: &mut Vec<u8>, xs: impl Iterator<Item = f32>) {
    for x in xs {
        out.extend_from_slice(&x.to_le_bytes());
    }
}

fn put_u32s(out: &mut Vec<u8>, xs: impl Iterator<Item = u32>) {
    for x in xs {
        out.extend_from_slice(&x.to_le_bytes());
    }
}

/// The topology message (type 1).
pub fn encode_topology(t: &Topology) -> Vec<u8> {
    let m = t.mesh;
    let n = m.positions.len();
    let b = m.bonds.len();
    let tri = m.triangles.len();
    let size = TOPOLOGY_HEADER + 4 * (3 * n + n + 2 * b + 3 * tri + 6 * b);
    let mut out = Vec::with_capacity(size);
    out.push(MSG_TOPOLOGY);
    out.push(PROTOCOL_VERSION);
    out.extend_from_slice(&0u16.to_le_bytes());
    out.extend_from_slice(&(n as u32).to_le_bytes());
    out.extend_from_slice(&(b as u32).to_le_bytes());
    out.extend_from_slice(&(tri as u32).to_le_bytes());
    out.extend_from_slice(&m.radius.to_le_bytes());
    out.extend_from_slice(&t.dt.to_le_bytes());
    out.extend_from_slice(&t.max_time.to_le_bytes());
    out.extend_from_slice(&t.transit_time.to_le_bytes());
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

/// The state one frame carries; positions and fragment ids are already little-endian bytes
/// (encoded once per snapshot by the simulation thread, then only copied per client).
pub struct FrameData<'a> {
    pub step: u64,
    pub time: f64,
    pub scalars: &'a Scalars,
    /// x, y, z per node as f32 LE (12 N bytes).
    pub positions_le: &'a [u8],
    pub n_nodes: u32,
}

/// f32 LE bytes of positions.
pub fn positions_le(positions: &[[f64; 3]]) -> Vec<u8> {
    let mut out = Vec::with_capacity(12 * positions.len());
    for p in positions {
        for c in p {
            out.extend_from_slice(&(*c as f32).to_le_bytes());
        }
    }
    out
}

/// u32 LE bytes.
pub fn u32s_le(xs: &[u32]) -> Vec<u8> {
    let mut out = Vec::with_capacity(4 * xs.len());
    put_u32s(&mut out, xs.iter().copied());
    out
}

/// A frame message (type 2). `ids_le` is the fragment id of every node as u32 LE (or none).
pub fn encode_frame(
    f: &FrameData,
    bonds: &[u32],
    ids_le: Option<&[u8]>,
    key: bool,
    last: bool,
) -> Vec<u8> {
    let mut flags = FLAG_POSITIONS;
    if ids_le.is_some() {
        flags |= FLAG_FRAGMENT_IDS;
    }
    if key {
        flags |= FLAG_KEY;
    }
    if last {
        flags |= FLAG_FINAL;
    }
    let ids = ids_le.unwrap_or(&[]);
    let size = FRAME_HEADER + f.positions_le.len() + 4 * bonds.len() + ids.len();
    let mut out = Vec::with_capacity(size);
    out.push(MSG_FRAME);
    out.push(PROTOCOL_VERSION);
    out.extend_from_slice(&flags.to_le_bytes());
    out.extend_from_slice(&f.n_nodes.to_le_bytes());
    out.extend_from_slice(&f.step.to_le_bytes());
    let s = f.scalars;
    for x in [
        f.time,
        s.kinetic,
        s.elastic,
        s.work,
        s.dissipated,
        s.released,
        s.broken_bonds as f64,
        s.n_fragments as f64,
        s.m_max_over_m_tot,
        s.mean_radius,
    ] {
        out.extend_from_slice(&x.to_le_bytes());
    }
    out.extend_from_slice(&(bonds.len() as u32).to_le_bytes());
    out.extend_from_slice(&((ids.len() / 4) as u32).to_le_bytes());
    debug_assert_eq!(out.len(), FRAME_HEADER);
    out.extend_from_slice(f.positions_le);
    put_u32s(&mut out, bonds.iter().copied());
    out.extend_from_slice(ids);
    debug_assert_eq!(out.len(), size);
    out
}
