// Decoder of the live stream (docs/protocol.md, version 1). Binary messages are viewed in place
// with typed arrays on the received ArrayBuffer; only q16 positions are decoded (into one
// reused buffer, which the view copies at its next render).

export const MSG_TOPOLOGY = 1;
export const MSG_FRAME = 2;
export const PROTOCOL_VERSION = 1;

export const FLAG_POSITIONS = 1;
export const FLAG_FRAGMENTS = 2;
export const FLAG_KEY = 4;
export const FLAG_FINAL = 8;
export const FLAG_Q16 = 16;
export const FLAG_IDS_DELTA = 32;

/** The stream options this decoder understands beyond the default layout (docs/protocol.md). */
export const COMPACT_QUERY = 'positions=q16&ids=delta';

let q16Positions = new Float32Array(0);

/** Decodes a q16 positions section at `off` (lo, step per axis, then u16 codes). */
function decodeQ16(buf, off, n) {
  const head = new Float32Array(buf, off, 6);
  const codes = new Uint16Array(buf, off + 24, 3 * n);
  if (q16Positions.length !== 3 * n) q16Positions = new Float32Array(3 * n);
  const p = q16Positions;
  const lx = head[0], ly = head[1], lz = head[2], qx = head[3], qy = head[4], qz = head[5];
  for (let j = 0; j < 3 * n; j += 3) {
    p[j] = lx + codes[j] * qx;
    p[j + 1] = ly + codes[j + 1] * qy;
    p[j + 2] = lz + codes[j + 2] * qz;
  }
  return p;
}

/** Message type of a binary message (1 topology, 2 frame). */
export function messageType(buf) {
  return new DataView(buf).getUint8(0);
}

/** Decodes a topology message into typed-array views on `buf`. */
export function parseTopology(buf) {
  const dv = new DataView(buf);
  if (dv.getUint8(0) !== MSG_TOPOLOGY) throw new Error('not a topology message');
  const version = dv.getUint8(1);
  if (version !== PROTOCOL_VERSION) throw new Error(`unsupported protocol version ${version}`);
  const n = dv.getUint32(4, true);
  const b = dv.getUint32(8, true);
  const t = dv.getUint32(12, true);
  const radius = dv.getFloat64(16, true);
  const dt = dv.getFloat64(24, true);
  const timeLimit = dv.getFloat64(32, true);
  const transitTime = dv.getFloat64(40, true);
  let off = 48;
  const take = (Ctor, count) => {
    const v = new Ctor(buf, off, count);
    off += count * 4;
    return v;
  };
  const positions = take(Float32Array, 3 * n);
  const masses = take(Float32Array, n);
  const bonds = take(Uint32Array, 2 * b);
  const triangles = take(Uint32Array, 3 * t);
  const cracks = take(Float32Array, 6 * b);
  if (off !== buf.byteLength) {
    throw new Error(`topology: expected ${off} bytes, got ${buf.byteLength}`);
  }
  return { n, b, t, radius, dt, timeLimit, transitTime, positions, masses, bonds, triangles, cracks };
}

/** Decodes a frame message into scalars and typed-array views on `buf`. */
export function parseFrame(buf) {
  const dv = new DataView(buf);
  if (dv.getUint8(0) !== MSG_FRAME) throw new Error('not a frame message');
  const flags = dv.getUint16(2, true);
  const n = dv.getUint32(4, true);
  const f64 = (o) => dv.getFloat64(o, true);
  const frame = {
    flags,
    key: (flags & FLAG_KEY) !== 0,
    final: (flags & FLAG_FINAL) !== 0,
    n,
    step: Number(dv.getBigUint64(8, true)),
    t: f64(16),
    kinetic: f64(24),
    elastic: f64(32),
    work: f64(40),
    dissipated: f64(48),
    released: f64(56),
    brokenBonds: f64(64),
    nFragments: f64(72),
    mMaxOverMTot: f64(80),
    meanRadius: f64(88),
    positions: null,
    broken: null,
    fragmentIds: null,
    fragmentDelta: null, // (node, id) pairs of the nodes whose id changed
  };
  const k = dv.getUint32(96, true);
  const nf = dv.getUint32(100, true);
  let off = 104;
  if (flags & FLAG_POSITIONS && flags & FLAG_Q16) {
    frame.positions = decodeQ16(buf, off, n);
    off += 24 + 6 * n + (n % 2) * 2;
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
