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

#[derive(Debug, Clone)]
pub struct Topology {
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

pub fn decode_topology(b: &[u8]) -> Result<Topology, String> {
    if b.len() < 48 {
        return Err(format!("topology: {} bytes, header needs 48", b.len()));
    }
    if b[0] != 1 || b[1] != 1 || u16_at(b, 2) != 0 {
        return Err(format!("topology: bad type/version/reserved {:?}", &b[..4]));
    }
    let n = u32_at(b, 4) as usize;
    let nb = u32_at(b, 8) as usize;
    let nt = u32_at(b, 12) as usize;
    let want = 48 + 4 * (3 * n + n + 2 * nb + 3 * nt + 6 * nb);
    if b.len() != want {
        return Err(format!("topology: {} bytes, expected {want}", b.len()));
    }
    let mut o = 48;
    let positions = f32s(b, o, 3 * n);
    o += 12 * n;
    let masses = f32s(b, o, n);
    o += 4 * n;
    let bl = u32s(b, o, 2 * nb);
    o += 8 * nb;
    let tl = u32s(b, o, 3 * nt);
    o += 12 * nt;
    let cracks = f32s(b, o, 6 * nb);
    let bonds: Vec<[u32; 2]> = bl.chunks(2).map(|c| [c[0], c[1]]).collect();
    for (k, &[i, j]) in bonds.iter().enumerate() {
        if i >= j || j as usize >= n {
            return Err(format!("topology: bond {k} = ({i}, {j}) with N = {n}"));
        }
    }
    let triangles: Vec<[u32; 3]> = tl.chunks(3).map(|c| [c[0], c[1], c[2]]).collect();
    if triangles.iter().flatten().any(|&v| v as usize >= n) {
        return Err("topology: triangle corner out of range".into());
    }
    if masses.iter().any(|m| !(m.is_finite() && *m > 0.0)) {
        return Err("topology: a node mass is not positive".into());
    }
    Ok(Topology {
        n,
        bonds,
        triangles,
        radius: f64_at(b, 16),
        dt: f64_at(b, 24),
        max_time: f64_at(b, 32),
        transit_time: f64_at(b, 40),
        positions,
        masses,
        cracks,
    })
}

#[derive(Debug, Clone)]
pub struct Frame {
    pub flags: u16,
    pub n: usize,
    pub step: u64,
    pub time: f64,
    /// kinetic, elastic, work, dissipated, released, broken, n_fragments, m_max/m_tot, radius.
    pub scalars: [f64; 9],
    pub positions: Option<Vec<f32>>,
    pub bonds: Vec<u32>,
    pub fragment_ids: Option<Vec<u32>>,
}

impl Frame {
    pub fn is_key(&self) -> bool {
        self.flags & 4 != 0
    }
    pub fn is_final(&self) -> bool {
        self.flags & 8 != 0
    }
    pub fn broken_count(&self) -> f64 {
        self.scalars[5]
    }
}

pub fn decode_frame(b: &[u8]) -> Result<Frame, String> {
    if b.len() < 104 {
        return Err(format!("frame: {} bytes, header needs 104", b.len()));
    }
    if b[0] != 2 || b[1] != 1 {
        return Err(format!("frame: bad type/version {:?}", &b[..2]));
    }
    let flags = u16_at(b, 2);
    if flags & !0xf != 0 {
        return Err(format!("frame: unknown flags {flags:#x}"));
    }
    let n = u32_at(b, 4) as usize;
    let k = u32_at(b, 96) as usize;
    let f = u32_at(b, 100) as usize;
    let has_pos = flags & 1 != 0;
    let has_ids = flags & 2 != 0;
    if has_ids != (f != 0) && n > 0 {
        return Err(format!("frame: flag bit 1 = {has_ids} but F = {f}"));
    }
    if f != 0 && f != n {
        return Err(format!("frame: F = {f}, must be 0 or N = {n}"));
    }
    let want = 104 + 4 * (if has_pos { 3 * n } else { 0 } + k + f);
    if b.len() != want {
        return Err(format!("frame: {} bytes, expected {want}", b.len()));
    }
    let mut scalars = [0.0; 9];
    for (i, s) in scalars.iter_mut().enumerate() {
        *s = f64_at(b, 24 + 8 * i);
    }
    let mut o = 104;
    let positions = has_pos.then(|| {
        let p = f32s(b, o, 3 * n);
        o += 12 * n;
        p
    });
    let bonds = u32s(b, o, k);
    o += 4 * k;
    let fragment_ids = has_ids.then(|| u32s(b, o, f));
    Ok(Frame {
        flags,
        n,
        step: u64_at(b, 8),
        time: f64_at(b, 16),
        scalars,
        positions,
        bonds,
        fragment_ids,
    })
}
