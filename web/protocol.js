// Decoder of the live stream (docs/protocol.md, version 1). Binary messages are viewed in place
// with typed arrays on the received ArrayBuffer: nothing is copied here.

export const MSG_TOPOLOGY = 1;
export const MSG_FRAME = 2;
export const PROTOCOL_VERSION = 1;

export const FLAG_POSITIONS = 1;
export const FLAG_FRAGMENTS = 2;
export const FLAG_KEY = 4;
export const FLAG_FINAL = 8;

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
  };
  const k = dv.getUint32(96, true);
  const nf = dv.getUint32(100, true);
  let off = 104;
  if (flags & FLAG_POSITIONS) {
    frame.positions = new Float32Array(buf, off, 3 * n);
    off += 12 * n;
  }
  frame.broken = new Uint32Array(buf, off, k);
  off += 4 * k;
  if ((flags & FLAG_FRAGMENTS) && nf > 0) {
    frame.fragmentIds = new Uint32Array(buf, off, nf);
    off += 4 * nf;
  }
  if (off !== buf.byteLength) {
    throw new Error(`frame: expected ${off} bytes, got ${buf.byteLength}`);
  }
  return frame;
}
