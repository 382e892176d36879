// Decoder of the live stream (docs/protocol.md, version 3). Binary messages are viewed in place
// with typed arrays on the received ArrayBuffer; only q16 positions are decoded (into one
// reused buffer, which the view copies at its next render). q16 changes and residuals apply to
// the codes of the frames before, so every frame must be parsed, in order.

export const MSG_TOPOLOGY = 1;
export const MSG_FRAME = 2;
export const PROTOCOL_VERSION = 3;

export const FLAG_POSITIONS = 1;
export const FLAG_FRAGMENTS = 2;
export const FLAG_KEY = 4;
export const FLAG_FINAL = 8;
export const FLAG_Q16 = 16;
export const FLAG_IDS_DELTA = 32;
export const FLAG_Q16_CHANGES = 64;
export const FLAG_Q16_RESIDUALS = 128;

/** Topology flag: compact (no bond list, no crack segments: derived from the triangles). */
export const TOPOLOGY_COMPACT = 1;
/** Topology flag: a plate throw; the header's plate block holds the plate. */
export const TOPOLOGY_PLATE = 2;
/** Offsets of the topology header's plate block and of the scalar table after it. */
const PLATE_BLOCK = 48;
const SCALAR_TABLE = PLATE_BLOCK + 56;

/** The stream options this decoder understands beyond the default layout (docs/protocol.md). */
export const COMPACT_QUERY = 'positions=q16changes&ids=delta&topology=compact';

// q16 decoding state: the codes of the frame before and of the one before that (q16 changes
// apply to the first; residuals to the first plus its change from the second), and the
// positions decoded from them (one reused buffer). Nothing is allocated per frame but the
// typed-array views on the message.
let q16Positions = new Float32Array(0);
let q16Codes = new Uint16Array(0);
let q16Prev = new Uint16Array(0);
let q16PrevValid = false; // q16Prev holds the codes of the frame before, on the same grid
const q16Grid = new Float32Array(6); // lo and step per axis of the codes held
let q16GridValid = false;

/** Positions from the current codes and a grid (lo, step per axis). */
function positionsFromCodes(n, head) {
  if (q16Positions.length !== 3 * n) q16Positions = new Float32Array(3 * n);
  const p = q16Positions, codes = q16Codes;
  const lx = head[0], ly = head[1], lz = head[2], qx = head[3], qy = head[4], qz = head[5];
  for (let j = 0; j < 3 * n; j += 3) {
    p[j] = lx + codes[j] * qx;
    p[j + 1] = ly + codes[j + 1] * qy;
    p[j + 2] = lz + codes[j + 2] * qz;
  }
  return p;
}

function sameGrid(head) {
  if (!q16GridValid) return false;
  for (let k = 0; k < 6; k++) if (q16Grid[k] !== head[k]) return false;
  return true;
}

/** Decodes a q16 positions section at `off` (grid, then u16 codes); returns its length. */
function decodeQ16(buf, off, n) {
  const head = new Float32Array(buf, off, 6);
  const keep = sameGrid(head) && q16Codes.length === 3 * n;
  if (q16Codes.length !== 3 * n) { q16Codes = new Uint16Array(3 * n); q16Prev = new Uint16Array(3 * n); }
  if (keep) q16Prev.set(q16Codes);
  q16PrevValid = keep;
  q16Codes.set(new Uint16Array(buf, off + 24, 3 * n));
  q16Grid.set(head);
  q16GridValid = true;
  return { positions: positionsFromCodes(n, head), length: 24 + 6 * n + (n % 2) * 2 };
}

/**
 * Applies a q16 changes section (i8 per code) or residuals section (4 bits per code, residual
 * + 8, low nibble first) at `off` to the codes of the frame before (and, for residuals, its
 * change from the frame before that). Layout: the grid (that of the frame before), the count E
 * of nodes sent whole, the packed values padded to 4 bytes, then per such node its index and
 * three u16 codes. Returns the positions and the section length. The codes and the positions
 * are computed in one pass (the nodes sent whole are corrected after it).
 */
function decodeQ16Packed(buf, off, n, residuals) {
  const head = new Float32Array(buf, off, 6);
  if (!sameGrid(head) || q16Codes.length !== 3 * n || (residuals && !q16PrevValid)) {
    throw new Error('q16 changes without the frames they are against');
  }
  if (q16Positions.length !== 3 * n) q16Positions = new Float32Array(3 * n);
  const dv = new DataView(buf);
  const whole = dv.getUint32(off + 24, true);
  const m = 3 * n;
  let start;
  if (residuals) {
    applyResiduals(new Uint8Array(buf, off + 28, Math.ceil(m / 2)), m, head);
    start = off + 28 + Math.ceil(Math.ceil(m / 2) / 4) * 4;
  } else {
    applyChanges(new Int8Array(buf, off + 28, m), m, head);
    start = off + 28 + Math.ceil(m / 4) * 4;
  }
  const codes = q16Codes, p = q16Positions;
  for (let w = 0; w < whole; w++) {
    const o = start + 12 * w;
    const i = dv.getUint32(o, true);
    if (i >= n) throw new Error(`q16 changes: node ${i} out of range`);
    for (let a = 0; a < 3; a++) {
      const c = dv.getUint16(o + 4 + 2 * a, true);
      codes[3 * i + a] = c;
      p[3 * i + a] = head[a] + c * head[3 + a];
    }
  }
  q16PrevValid = true;
  return { positions: p, length: start - off + 12 * whole };
}

/** Codes += the i8 changes (the codes before kept as the previous ones), positions from them. */
function applyChanges(changes, m, head) {
  const codes = q16Codes, prev = q16Prev, p = q16Positions;
  const lx = head[0], ly = head[1], lz = head[2], qx = head[3], qy = head[4], qz = head[5];
  for (let j = 0; j < m; j += 3) {
    const a = codes[j], b = codes[j + 1], c = codes[j + 2];
    const na = (a + changes[j]) & 0xffff, nb = (b + changes[j + 1]) & 0xffff, nc = (c + changes[j + 2]) & 0xffff;
    prev[j] = a; prev[j + 1] = b; prev[j + 2] = c;
    codes[j] = na; codes[j + 1] = nb; codes[j + 2] = nc;
    p[j] = lx + na * qx; p[j + 1] = ly + nb * qy; p[j + 2] = lz + nc * qz;
  }
}

/** Codes += their change from the frame before + the 4-bit residuals, positions from them. */
function applyResiduals(packed, m, head) {
  const codes = q16Codes, prev = q16Prev, p = q16Positions;
  const lx = head[0], ly = head[1], lz = head[2], qx = head[3], qy = head[4], qz = head[5];
  for (let j = 0; j < m; j += 3) {
    const j1 = j + 1, j2 = j + 2;
    const ra = ((packed[j >> 1] >> ((j & 1) << 2)) & 15) - 8;
    const rb = ((packed[j1 >> 1] >> ((j1 & 1) << 2)) & 15) - 8;
    const rc = ((packed[j2 >> 1] >> ((j2 & 1) << 2)) & 15) - 8;
    const a = codes[j], b = codes[j1], c = codes[j2];
    const na = (a + (a - prev[j]) + ra) & 0xffff;
    const nb = (b + (b - prev[j1]) + rb) & 0xffff;
    const nc = (c + (c - prev[j2]) + rc) & 0xffff;
    prev[j] = a; prev[j + 1] = b; prev[j + 2] = c;
    codes[j] = na; codes[j + 1] = nb; codes[j + 2] = nc;
    p[j] = lx + na * qx; p[j + 1] = ly + nb * qy; p[j + 2] = lz + nc * qz;
  }
}

/** Message type of a binary message (1 topology, 2 frame). */
export function messageType(buf) {
  return new DataView(buf).getUint8(0);
}

/** Decodes a topology message into typed-array views on `buf` (a compact one: the bonds and
 *  crack segments derived from the triangles). */
export function parseTopology(buf) {
  const dv = new DataView(buf);
  if (dv.getUint8(0) !== MSG_TOPOLOGY) throw new Error('not a topology message');
  const version = dv.getUint8(1);
  if (version !== PROTOCOL_VERSION) throw new Error(`unsupported protocol version ${version}`);
  const flags = dv.getUint16(2, true);
  if (flags & ~(TOPOLOGY_COMPACT | TOPOLOGY_PLATE)) throw new Error(`topology: unknown flags ${flags}`);
  const compact = (flags & TOPOLOGY_COMPACT) !== 0;
  const n = dv.getUint32(4, true);
  const b = dv.getUint32(8, true);
  const t = dv.getUint32(12, true);
  const radius = dv.getFloat64(16, true);
  const dt = dv.getFloat64(24, true);
  const timeLimit = dv.getFloat64(32, true);
  const transitTime = dv.getFloat64(40, true);
  const plate = (flags & TOPOLOGY_PLATE) ? parsePlate(dv) : null;
  // The scalar table: S, the JSON's length L, the JSON, zero padding to 4 bytes.
  const nScalars = dv.getUint32(SCALAR_TABLE, true);
  const tableLen = dv.getUint32(SCALAR_TABLE + 4, true);
  const scalarFields = JSON.parse(new TextDecoder().decode(new Uint8Array(buf, SCALAR_TABLE + 8, tableLen)));
  if (!Array.isArray(scalarFields) || scalarFields.length !== nScalars) {
    throw new Error(`topology: scalar table of ${scalarFields.length} entries, S = ${nScalars}`);
  }
  let off = SCALAR_TABLE + 8 + Math.ceil(tableLen / 4) * 4;
  const take = (Ctor, count) => {
    const v = new Ctor(buf, off, count);
    off += count * 4;
    return v;
  };
  const positions = take(Float32Array, 3 * n);
  const masses = take(Float32Array, n);
  let bonds = compact ? null : take(Uint32Array, 2 * b);
  const triangles = take(Uint32Array, 3 * t);
  let cracks = compact ? null : take(Float32Array, 6 * b);
  if (off !== buf.byteLength) {
    throw new Error(`topology: expected ${off} bytes, got ${buf.byteLength}`);
  }
  if (compact) {
    ({ bonds, cracks } = deriveBondsAndCracks(n, triangles, positions, radius));
    if (bonds.length !== 2 * b) throw new Error(`topology: ${bonds.length / 2} edges, B = ${b}`);
  }
  return {
    n, b, t, radius, dt, timeLimit, transitTime, positions, masses, bonds, triangles, cracks, compact,
    scalarFields, scalarNames: scalarFields.map((f) => f.name), plate,
  };
}

/** The plate block: the plane through `centre` with unit `normal` (toward the shell), drawn as
 *  the square of half-width `halfWidth` around `centre` (m, the nodes' coordinates). */
function parsePlate(dv) {
  const x = Array.from({ length: 7 }, (_, k) => dv.getFloat64(PLATE_BLOCK + 8 * k, true));
  const plate = { centre: x.slice(0, 3), normal: x.slice(3, 6), halfWidth: x[6] };
  const len = Math.hypot(...plate.normal);
  if (!x.every(Number.isFinite) || Math.abs(len - 1) > 1e-9 || !(plate.halfWidth > 0)) {
    throw new Error(`topology: bad plate block ${x.join(', ')}`);
  }
  return plate;
}

/** What a compact topology leaves out (docs/protocol.md): the bonds, every triangle edge
 *  (i, j) with i < j ascending by (i, j), and each bond's crack segment, from the circumcentre
 *  of the triangle left of i -> j to that of the one left of j -> i; the circumcentre of the
 *  triangle (a, b, c) is R unit((b - a) x (c - a)) of the corners' unit vectors. */
export function deriveBondsAndCracks(n, triangles, positions, radius) {
  const t = triangles.length / 3;
  // Directed edges a -> b bucketed by a (CSR), each with the triangle on its left.
  const start = new Uint32Array(n + 1);
  for (let k = 0; k < 3 * t; k++) start[triangles[k] + 1]++;
  for (let i = 0; i < n; i++) start[i + 1] += start[i];
  const fill = start.slice(0, n);
  const to = new Uint32Array(3 * t), tri = new Uint32Array(3 * t);
  for (let f = 0; f < t; f++) {
    for (let k = 0; k < 3; k++) {
      const a = triangles[3 * f + k], e = fill[a]++;
      to[e] = triangles[3 * f + (k + 1) % 3];
      tri[e] = f;
    }
  }
  const left = (a, b) => {
    for (let e = start[a]; e < start[a + 1]; e++) if (to[e] === b) return tri[e];
    throw new Error(`topology: edge ${a} -> ${b} has no twin`);
  };
  // Unit spherical circumcentre of every triangle, times R.
  const cc = new Float64Array(3 * t);
  const p = positions;
  const unit = new Float64Array(3 * n);
  for (let i = 0; i < n; i++) {
    const x = p[3 * i], y = p[3 * i + 1], z = p[3 * i + 2];
    const r = Math.sqrt(x * x + y * y + z * z);
    unit[3 * i] = x / r; unit[3 * i + 1] = y / r; unit[3 * i + 2] = z / r;
  }
  for (let f = 0; f < t; f++) {
    const a = 3 * triangles[3 * f], b = 3 * triangles[3 * f + 1], c = 3 * triangles[3 * f + 2];
    const ux = unit[b] - unit[a], uy = unit[b + 1] - unit[a + 1], uz = unit[b + 2] - unit[a + 2];
    const wx = unit[c] - unit[a], wy = unit[c + 1] - unit[a + 1], wz = unit[c + 2] - unit[a + 2];
    const x = uy * wz - uz * wy, y = uz * wx - ux * wz, z = ux * wy - uy * wx;
    const s = radius / Math.sqrt(x * x + y * y + z * z);
    cc[3 * f] = x * s; cc[3 * f + 1] = y * s; cc[3 * f + 2] = z * s;
  }
  // Each node's edges ascending by their other end (insertion sort: about six per node).
  for (let a = 0; a < n; a++) {
    for (let e = start[a] + 1; e < start[a + 1]; e++) {
      const b = to[e], f = tri[e];
      let k = e;
      for (; k > start[a] && to[k - 1] > b; k--) { to[k] = to[k - 1]; tri[k] = tri[k - 1]; }
      to[k] = b; tri[k] = f;
    }
  }
  let count = 0;
  for (let a = 0; a < n; a++) for (let e = start[a]; e < start[a + 1]; e++) if (to[e] > a) count++;
  const bonds = new Uint32Array(2 * count);
  for (let a = 0, k = 0; a < n; a++) {
    for (let e = start[a]; e < start[a + 1]; e++) if (to[e] > a) { bonds[k++] = a; bonds[k++] = to[e]; }
  }
  const cracks = new Float32Array(3 * bonds.length);
  for (let k = 0; k < bonds.length / 2; k++) {
    const i = bonds[2 * k], j = bonds[2 * k + 1];
    const t1 = 3 * left(i, j), t2 = 3 * left(j, i);
    for (let d = 0; d < 3; d++) {
      cracks[6 * k + d] = cc[t1 + d];
      cracks[6 * k + 3 + d] = cc[t2 + d];
    }
  }
  return { bonds, cracks };
}

/** Offset of a frame's positions section: after the header of 40 + 8 S bytes. */
export function framePositionsOffset(buf) {
  return 40 + 8 * new DataView(buf).getUint32(32, true);
}

/**
 * Decodes a frame message into its scalars and typed-array views on `buf`. `scalarNames` are
 * the topology's (`parseTopology(...).scalarNames`): `frame.scalars` maps each name to its
 * value (without names, the values are keyed by their index).
 */
export function parseFrame(buf, scalarNames = []) {
  const dv = new DataView(buf);
  if (dv.getUint8(0) !== MSG_FRAME) throw new Error('not a frame message');
  const version = dv.getUint8(1);
  if (version !== PROTOCOL_VERSION) throw new Error(`unsupported protocol version ${version}`);
  const flags = dv.getUint16(2, true);
  const n = dv.getUint32(4, true);
  const nScalars = dv.getUint32(32, true);
  const scalars = {};
  for (let k = 0; k < nScalars; k++) scalars[scalarNames[k] ?? k] = dv.getFloat64(40 + 8 * k, true);
  const frame = {
    flags,
    key: (flags & FLAG_KEY) !== 0,
    final: (flags & FLAG_FINAL) !== 0,
    n,
    step: Number(dv.getBigUint64(8, true)),
    t: dv.getFloat64(16, true),
    scalars,
    positions: null,
    broken: null,
    fragmentIds: null,
    fragmentDelta: null, // (node, id) pairs of the nodes whose id changed
  };
  const k = dv.getUint32(24, true);
  const nf = dv.getUint32(28, true);
  let off = 40 + 8 * nScalars;
  if (flags & FLAG_POSITIONS && flags & FLAG_Q16) {
    const packed = flags & (FLAG_Q16_CHANGES | FLAG_Q16_RESIDUALS);
    const d = packed ? decodeQ16Packed(buf, off, n, (flags & FLAG_Q16_RESIDUALS) !== 0) : decodeQ16(buf, off, n);
    frame.positions = d.positions;
    off += d.length;
  } else if (flags & FLAG_POSITIONS) {
    frame.positions = new Float32Array(buf, off, 3 * n);
    off += 12 * n;
  }
  frame.broken = new Uint32Array(buf, off, k);
  off += 4 * k;
  if ((flags & FLAG_FRAGMENTS) && (flags & FLAG_IDS_DELTA)) {
    frame.fragmentDelta = new Uint32Array(buf, off, 2 * nf);
    off += 8 * nf;
  } else if ((flags & FLAG_FRAGMENTS) && nf > 0) {
    frame.fragmentIds = new Uint32Array(buf, off, nf);
    off += 4 * nf;
  }
  if (off !== buf.byteLength) {
    throw new Error(`frame: expected ${off} bytes, got ${buf.byteLength}`);
  }
  return frame;
}

/** Applies a frame's fragment ids (all, or the changed ones) to `ids`; false if it has none. */
export function applyFragmentIds(frame, ids) {
  if (frame.fragmentIds) {
    ids.set(frame.fragmentIds);
    return true;
  }
  const d = frame.fragmentDelta;
  if (!d) return false;
  for (let q = 0; q < d.length; q += 2) if (d[q] < ids.length) ids[d[q]] = d[q + 1];
  return true;
}
