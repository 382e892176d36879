//! Decoding of the binary stream messages, byte by byte after docs/protocol.md. Every length
//! and flag is checked; a violation is an `Err` with what was wrong.

fn u16_at(b: &[u8], o: usize) -> u16 {
    u16::from_le_bytes([b[o], b[o + 1]])
}
fn u32_at(b: &[u8], o: usize) -> u32 {
    u32::from_le_bytes(b[o..o + 4].try_into().unwrap())
}
fn u64_at(b: &[u8], o: usize) -> u64 {
    u64::from_le_bytes(b[o..o + 8].try_into().unwrap())
}
fn f64_at(b: &[u8], o: usize) -> f64 {
    f64::from_le_bytes(b[o..o + 8].try_into().unwrap())
}
fn f32s(b: &[u8], o: usize, n: usize) -> Vec<f32> {
    (0..n)
        .map(|k| f32::from_le_bytes(b[o + 4 * k..o + 4 * k + 4].try_into().unwrap()))
        .collect()
}
fn u32s(b: &[u8], o: usize, n: usize) -> Vec<u32> {
    (0..n).map(|k| u32_at(b, o + 4 * k)).collect()
}
fn f32_at(b: &[u8], o: usize) -> f32 {
    f32::from_le_bytes(b[o..o + 4].try_into().unwrap())
}

/// The protocol version this client decodes.
pub const PROTOCOL_VERSION: u8 = 2;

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
}

/// Topology flag bit 0: compact (no bond list, no crack segments; derived from the triangles).
pub const TOPOLOGY_COMPACT: u16 = 1;

pub fn decode_topology(b: &[u8]) -> Result<Topology, String> {
    if b.len() < 56 {
        return Err(format!("topology: {} bytes, header needs 56", b.len()));
    }
    let flags = u16_at(b, 2);
    if b[0] != 1 || b[1] != PROTOCOL_VERSION || flags & !TOPOLOGY_COMPACT != 0 {
        return Err(format!("topology: bad type/version/flags {:?}", &b[..4]));
    }
    let compact = flags & TOPOLOGY_COMPACT != 0;
    let n = u32_at(b, 4) as usize;
    let nb = u32_at(b, 8) as usize;
    let nt = u32_at(b, 12) as usize;
    let (scalars, table_len) = decode_scalar_table(b)?;
    let want = match compact {
        false => table_len + 4 * (3 * n + n + 2 * nb + 3 * nt + 6 * nb),
        true => table_len + 4 * (3 * n + n + 3 * nt),
    };
    if b.len() != 48 + want {
        return Err(format!(
            "topology: {} bytes, expected {}",
            b.len(),
            48 + want
        ));
    }
    let mut o = 48 + table_len;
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
    })
}

/// The scalar table at offset 48: the S scalars, in order, and the section's length (8 + L
/// rounded up to a multiple of 4). Every entry must have a name, a label, a group and the
/// integer flag.
fn decode_scalar_table(b: &[u8]) -> Result<(Vec<ScalarEntry>, usize), String> {
    let (count, len) = (u32_at(b, 48) as usize, u32_at(b, 52) as usize);
    let end = 56 + len;
    let section = 8 + len.next_multiple_of(4);
    let text = b.get(56..end).ok_or("topology: scalar table cut short")?;
    if b.get(end..48 + section)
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
