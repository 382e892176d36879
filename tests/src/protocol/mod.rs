//! Decoding of the binary stream messages, byte by byte after docs/protocol.md. Every length
//! and flag is checked; a violation is an `Err` with what was wrong. The topology message is
//! in [`topology`], the frames here.

mod read;
mod topology;

pub use read::PROTOCOL_VERSION;
use read::{f32_at, f32s, f64_at, u16_at, u32_at, u32s, u64_at};
pub use topology::{
    decode_topology, derive_bonds_and_cracks, Plate, ScalarEntry, Topology, TOPOLOGY_COMPACT,
    TOPOLOGY_PLATE,
};

/// Flag bits of a frame (docs/protocol.md).
pub const FLAG_POSITIONS: u16 = 1;
pub const FLAG_IDS: u16 = 2;
pub const FLAG_KEY: u16 = 4;
pub const FLAG_FINAL: u16 = 8;
pub const FLAG_Q16: u16 = 16;
pub const FLAG_IDS_DELTA: u16 = 32;
pub const FLAG_Q16_CHANGES: u16 = 64;
pub const FLAG_Q16_RESIDUALS: u16 = 128;

/// What a client keeps between frames to decode q16 changes and residuals: the codes and grid
/// of the frame before (none after an f32 frame), and how far each code moved from the frame
/// before that (if both were on the same grid).
#[derive(Debug, Default, Clone)]
pub struct Q16State {
    pub codes: Vec<u16>,
    pub grid: Option<Q16Box>,
    pub changes: Option<Vec<i32>>,
}

/// The q16 positions section's box: origin and step per axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Q16Box {
    pub lo: [f32; 3],
    pub step: [f32; 3],
}

/// The fragment ids a frame carries.
#[derive(Debug, Clone, PartialEq)]
pub enum FragmentIds {
    /// The id of every node.
    Full(Vec<u32>),
    /// (node, id) of the nodes whose id changed since the ids the client received last.
    Delta(Vec<(u32, u32)>),
}

impl FragmentIds {
    /// Applies these ids to the last ones (`None` before the first); a delta needs them.
    pub fn apply(&self, last: Option<Vec<u32>>) -> Result<Vec<u32>, String> {
        match (self, last) {
            (FragmentIds::Full(ids), _) => Ok(ids.clone()),
            (FragmentIds::Delta(_), None) => Err("fragment id delta without earlier ids".into()),
            (FragmentIds::Delta(pairs), Some(mut ids)) => {
                for &(node, id) in pairs {
                    let slot = ids
                        .get_mut(node as usize)
                        .ok_or(format!("fragment id delta for node {node} out of range"))?;
                    *slot = id;
                }
                Ok(ids)
            }
        }
    }
}

#[derive(Debug, Clone)]
pub struct Frame {
    pub flags: u16,
    pub n: usize,
    pub step: u64,
    pub time: f64,
    /// The scalars in the order of the topology's scalar table.
    pub scalars: Vec<f64>,
    /// x, y, z per node; for a q16 frame decoded in f64 as lo + code * step.
    pub positions: Option<Vec<f64>>,
    /// The box of a q16 frame.
    pub q16: Option<Q16Box>,
    pub bonds: Vec<u32>,
    pub fragment_ids: Option<FragmentIds>,
}

impl Frame {
    pub fn is_key(&self) -> bool {
        self.flags & FLAG_KEY != 0
    }
    pub fn is_final(&self) -> bool {
        self.flags & FLAG_FINAL != 0
    }
    /// The scalar `name` of the topology's table, if it lists it.
    pub fn scalar(&self, topology: &Topology, name: &str) -> Option<f64> {
        let k = topology.scalars.iter().position(|s| s.name == name)?;
        self.scalars.get(k).copied()
    }
}

/// The positions section at `o`: (decoded positions, q16 box, section length). A q16 section
/// replaces the codes in `state`; a q16 changes section applies to them.
fn decode_positions(
    b: &[u8],
    o: usize,
    n: usize,
    flags: u16,
    state: &mut Q16State,
) -> Result<(Vec<f64>, Option<Q16Box>, usize), String> {
    if flags & FLAG_Q16 == 0 {
        let len = 12 * n;
        let p = b.get(o..o + len).ok_or("frame: positions cut short")?;
        *state = Q16State::default();
        return Ok((
            f32s(p, 0, 3 * n).into_iter().map(f64::from).collect(),
            None,
            len,
        ));
    }
    let head = b.get(o..o + 24).ok_or("frame: q16 grid cut short")?;
    let bx = Q16Box {
        lo: [0, 1, 2].map(|a| f32_at(head, 4 * a)),
        step: [0, 1, 2].map(|a| f32_at(head, 12 + 4 * a)),
    };
    if bx.step.iter().any(|s| !(s.is_finite() && *s >= 0.0)) || bx.lo.iter().any(|l| !l.is_finite())
    {
        return Err(format!("frame: bad q16 box {bx:?}"));
    }
    let packed = flags & (FLAG_Q16_CHANGES | FLAG_Q16_RESIDUALS);
    let len = if packed == 0 {
        take_q16_codes(b, o, n, bx, state)?
    } else {
        apply_q16_packed(b, o, n, packed, bx, state)?
    };
    state.grid = Some(bx);
    let xyz = state
        .codes
        .iter()
        .enumerate()
        .map(|(k, &code)| bx.lo[k % 3] as f64 + code as f64 * bx.step[k % 3] as f64)
        .collect();
    Ok((xyz, Some(bx), len))
}

/// A q16 section at `o` on grid `bx`: its codes replace those in `state`; its length.
fn take_q16_codes(
    b: &[u8],
    o: usize,
    n: usize,
    bx: Q16Box,
    state: &mut Q16State,
) -> Result<usize, String> {
    let len = 24 + (6 * n).next_multiple_of(4);
    let p = b.get(o..o + len).ok_or("frame: q16 positions cut short")?;
    if p[24 + 6 * n..].iter().any(|&z| z != 0) {
        return Err("frame: q16 padding not zero".into());
    }
    let codes: Vec<u16> = (0..3 * n)
        .map(|k| u16::from_le_bytes([p[24 + 2 * k], p[25 + 2 * k]]))
        .collect();
    // On the grid of the frame before, the codes tell how far each moved since.
    state.changes = (state.grid == Some(bx) && state.codes.len() == codes.len()).then(|| {
        codes
            .iter()
            .zip(&state.codes)
            .map(|(&c, &p)| c as i32 - p as i32)
            .collect()
    });
    state.codes = codes;
    Ok(len)
}

/// A q16 changes or residuals section (`packed`: its flag) at `o` on grid `bx`, applied to the
/// codes in `state`; its length.
fn apply_q16_packed(
    b: &[u8],
    o: usize,
    n: usize,
    packed: u16,
    bx: Q16Box,
    state: &mut Q16State,
) -> Result<usize, String> {
    if packed == FLAG_Q16_CHANGES | FLAG_Q16_RESIDUALS {
        return Err("frame: q16 changes and residuals flags together".into());
    }
    if state.grid != Some(bx) || state.codes.len() != 3 * n {
        return Err(format!(
            "frame: q16 changes against {:?} ({} codes), the frame before had {:?} ({})",
            bx,
            3 * n,
            state.grid,
            state.codes.len()
        ));
    }
    let residuals = packed == FLAG_Q16_RESIDUALS;
    let before = match (residuals, &state.changes) {
        (false, _) => vec![0; 3 * n],
        (true, Some(c)) => c.clone(),
        (true, None) => {
            return Err("frame: q16 residuals without two frames before on this grid".into())
        }
    };
    let whole = b.get(o + 24..o + 28).map(|w| u32_at(w, 0) as usize);
    let whole = whole.ok_or("frame: q16 changes cut short")?;
    if whole > n {
        return Err(format!("frame: {whole} nodes sent whole of N = {n}"));
    }
    let packed_len = if residuals {
        (3 * n).div_ceil(2)
    } else {
        3 * n
    };
    let values_end = 28 + packed_len.next_multiple_of(4);
    let len = values_end + 12 * whole;
    let p = b.get(o..o + len).ok_or("frame: q16 changes cut short")?;
    if p[28 + packed_len..values_end].iter().any(|&z| z != 0) {
        return Err("frame: q16 changes padding not zero".into());
    }
    if residuals && 3 * n % 2 == 1 && p[28 + packed_len - 1] >> 4 != 0 {
        return Err("frame: q16 residuals: last nibble not zero".into());
    }
    // The value of code k: an i8 change, or a residual stored as residual + 8.
    let value = |k: usize| -> Result<i32, String> {
        if residuals {
            let v = ((p[28 + k / 2] >> (4 * (k % 2))) & 15) as i32 - 8;
            if v == -8 {
                return Err(format!("frame: q16 residual nibble 0 at code {k}"));
            }
            Ok(v)
        } else {
            let v = p[28 + k] as i8 as i32;
            if v == -128 {
                return Err(format!("frame: q16 change -128 at code {k}"));
            }
            Ok(v)
        }
    };
    let mut whole_nodes = vec![None; n];
    for w in 0..whole {
        let e = &p[values_end + 12 * w..values_end + 12 * (w + 1)];
        let i = u32_at(e, 0) as usize;
        if i >= n || e[10..12] != [0, 0] || whole_nodes[i].is_some() {
            return Err(format!("frame: bad node sent whole: {e:?}"));
        }
        whole_nodes[i] = Some([0, 1, 2].map(|a| u16::from_le_bytes([e[4 + 2 * a], e[5 + 2 * a]])));
    }
    let mut changes = before;
    for (k, change) in changes.iter_mut().enumerate() {
        let v = value(k)?;
        let (i, a) = (k / 3, k % 3);
        let d = match whole_nodes[i] {
            Some(c) => {
                // Its packed values are placeholders: 0 (a change) or 8 (a residual).
                if v != 0 {
                    return Err(format!("frame: node {i} sent whole has value {v}"));
                }
                c[a] as i32 - state.codes[k] as i32
            }
            None => *change + v,
        };
        let next = state.codes[k] as i32 + d;
        state.codes[k] =
            u16::try_from(next).map_err(|_| format!("frame: code {k} changed to {next}"))?;
        *change = d;
    }
    state.changes = Some(changes);
    Ok(len)
}

/// Decodes a frame; `state` carries the q16 codes from one frame to the next.
pub fn decode_frame(b: &[u8], state: &mut Q16State) -> Result<Frame, String> {
    if b.len() < 40 {
        return Err(format!("frame: {} bytes, header needs 40", b.len()));
    }
    if b[0] != 2 || b[1] != PROTOCOL_VERSION {
        return Err(format!("frame: bad type/version {:?}", &b[..2]));
    }
    let n_scalars = u32_at(b, 32) as usize;
    let header = 40 + 8 * n_scalars;
    if b.len() < header || u32_at(b, 36) != 0 {
        return Err(format!(
            "frame: {} bytes, header of {n_scalars} scalars needs {header}; reserved {}",
            b.len(),
            u32_at(b, 36)
        ));
    }
    let flags = u16_at(b, 2);
    if flags & !0xff != 0 {
        return Err(format!("frame: unknown flags {flags:#x}"));
    }
    let n = u32_at(b, 4) as usize;
    let k = u32_at(b, 24) as usize;
    let f = u32_at(b, 28) as usize;
    let has_pos = flags & FLAG_POSITIONS != 0;
    let has_ids = flags & FLAG_IDS != 0;
    let delta = flags & FLAG_IDS_DELTA != 0;
    if delta && !has_ids {
        return Err("frame: delta flag without the fragment-id flag".into());
    }
    if flags & FLAG_Q16 != 0 && !has_pos {
        return Err("frame: q16 flag without positions".into());
    }
    let packed = flags & (FLAG_Q16_CHANGES | FLAG_Q16_RESIDUALS);
    if packed != 0 && flags & FLAG_Q16 == 0 {
        return Err("frame: q16 changes flag without the q16 flag".into());
    }
    if packed != 0 && flags & FLAG_KEY != 0 {
        return Err("frame: a key frame with q16 changes".into());
    }
    if delta {
        if f > n {
            return Err(format!("frame: {f} fragment id changes for N = {n}"));
        }
    } else {
        if has_ids != (f != 0) && n > 0 {
            return Err(format!("frame: flag bit 1 = {has_ids} but F = {f}"));
        }
        if f != 0 && f != n {
            return Err(format!("frame: F = {f}, must be 0 or N = {n}"));
        }
    }
    let scalars: Vec<f64> = (0..n_scalars).map(|i| f64_at(b, 40 + 8 * i)).collect();
    let mut o = header;
    let (positions, q16) = if has_pos {
        let (p, bx, len) = decode_positions(b, o, n, flags, state)?;
        o += len;
        (Some(p), bx)
    } else {
        (None, None)
    };
    let ids_len = if delta { 8 * f } else { 4 * f };
    if b.len() != o + 4 * k + ids_len {
        return Err(format!(
            "frame: {} bytes, expected {}",
            b.len(),
            o + 4 * k + ids_len
        ));
    }
    let bonds = u32s(b, o, k);
    o += 4 * k;
    let fragment_ids = has_ids.then(|| {
        if delta {
            let pairs: Vec<(u32, u32)> =
                u32s(b, o, 2 * f).chunks(2).map(|c| (c[0], c[1])).collect();
            FragmentIds::Delta(pairs)
        } else {
            FragmentIds::Full(u32s(b, o, f))
        }
    });
    Ok(Frame {
        flags,
        n,
        step: u64_at(b, 8),
        time: f64_at(b, 16),
        scalars,
        positions,
        q16,
        bonds,
        fragment_ids,
    })
}
