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
/// Positions as 16-bit codes in the frame's bounding box (asked for with `?positions=q16`).
pub const FLAG_Q16: u16 = 16;
/// Fragment ids as (node, id) pairs of the nodes that changed (asked for with `?ids=delta`).
pub const FLAG_IDS_DELTA: u16 = 32;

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

/// How a client wants positions: the f32 default, or 16-bit quantised (`?positions=q16`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PositionLayout {
    #[default]
    F32,
    Q16,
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

/// The f32 positions section: x, y, z per node, LE (12 N bytes).
pub fn positions_f32(xyz: &[f32]) -> Vec<u8> {
    let mut out = Vec::with_capacity(4 * xyz.len());
    put_f32s(&mut out, xyz.iter().copied());
    out
}

/// Largest quantised coordinate.
const Q16_MAX: f64 = 65535.0;

/// Smallest f32 step q with 65535 q >= hi - lo, so every coordinate of the box has a code.
fn q16_step(lo: f32, hi: f32) -> f32 {
    let extent = hi as f64 - lo as f64;
    let mut q = (extent / Q16_MAX) as f32;
    while (q as f64) * Q16_MAX < extent {
        q = f32::from_bits(q.to_bits() + 1);
    }
    q
}

/// The q16 positions section (docs/protocol.md): the frame's bounding box origin and step per
/// axis (f32 x 3 each), then per node and axis `round((x - lo) / q)` as u16, padded to 4 bytes.
/// Half the bytes of f32, within q / 2 of the f32 positions.
pub fn positions_q16(xyz: &[f32]) -> Vec<u8> {
    let mut lo = [f32::INFINITY; 3];
    let mut hi = [f32::NEG_INFINITY; 3];
    for p in xyz.chunks_exact(3) {
        for a in 0..3 {
            if p[a].is_finite() {
                lo[a] = lo[a].min(p[a]);
                hi[a] = hi[a].max(p[a]);
            }
        }
    }
    for a in 0..3 {
        if lo[a] > hi[a] {
            (lo[a], hi[a]) = (0.0, 0.0);
        }
    }
    let q = [0, 1, 2].map(|a| q16_step(lo[a], hi[a]));
    let inv = q.map(|q| if q > 0.0 { 1.0 / q as f64 } else { 0.0 });
    let codes = 2 * xyz.len();
    let mut out = Vec::with_capacity(24 + codes.next_multiple_of(4));
    put_f32s(&mut out, lo.iter().chain(q.iter()).copied());
    out.resize(24 + codes.next_multiple_of(4), 0);
    let lo = lo.map(f64::from);
    for (p, o) in xyz.chunks_exact(3).zip(out[24..].chunks_exact_mut(6)) {
        for a in 0..3 {
            // The offset is >= 0, so + 0.5 and truncation round it to the nearest code (without
            // SSE4.1, `round` is a libm call: 6x slower). `as` saturates: a non-finite
            // coordinate of a diverged run lands on the box.
            let k = ((p[a] as f64 - lo[a]) * inv[a] + 0.5) as u16;
            o[2 * a..2 * a + 2].copy_from_slice(&k.to_le_bytes());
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

/// A frame message (type 2).
pub fn encode_frame(
    f: &FrameData,
    bonds: &[u32],
    ids: IdsSection,
    key: bool,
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
    if f.layout == PositionLayout::Q16 {
        flags |= FLAG_Q16;
    }
    if key {
        flags |= FLAG_KEY;
    }
    if last {
        flags |= FLAG_FINAL;
    }
    let size = FRAME_HEADER + f.positions.len() + 4 * bonds.len() + ids.len();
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
    out.extend_from_slice(&(n_ids as u32).to_le_bytes());
    debug_assert_eq!(out.len(), FRAME_HEADER);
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
    fn q16_codes_are_within_half_a_step() {
        let xyz: Vec<f32> = (0..3000)
            .map(|k| ((k as f32) * 0.7369).sin() * (1.0 + (k % 3) as f32))
            .collect();
        let b = positions_q16(&xyz);
        assert_eq!(b.len(), 24 + 6000);
        let f = |o: usize| f32::from_le_bytes(b[o..o + 4].try_into().unwrap()) as f64;
        let (lo, q) = ([f(0), f(4), f(8)], [f(12), f(16), f(20)]);
        for (i, &x) in xyz.iter().enumerate() {
            let k = u16::from_le_bytes([b[24 + 2 * i], b[25 + 2 * i]]) as f64;
            let a = i % 3;
            assert!((lo[a] + k * q[a] - x as f64).abs() <= 0.5 * q[a] * (1.0 + 1e-9));
        }
    }

    #[test]
    fn q16_of_a_flat_or_odd_set_is_well_formed() {
        let b = positions_q16(&[1.0, 2.0, 3.0]);
        assert_eq!(b.len(), 24 + 8);
        assert!(b[24..].iter().all(|&c| c == 0));
        assert_eq!(positions_q16(&[]).len(), 24);
    }
}
