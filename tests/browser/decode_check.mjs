// Decodes recorded stream messages with the page's own decoder (web/protocol.js) and compares
// the positions of a compact stream with those of an f32 stream of the same run, frame by frame
// at the steps both have. Run by tests/tests/stream.rs (q16_changes_follow_a_gently_loaded_shell):
//
//   node tests/browser/decode_check.mjs REFERENCE COMPACT
//
// Each file holds the binary messages of one client, each as a u32 LE length and the bytes.
// Prints one JSON line: frames, changes and residuals frames, frames in common, the largest
// difference in q16 steps, and how the compact stream's topology compares with the reference's
// (whether it was compact, the same bonds, and the largest difference of a crack segment's
// coordinates, in units of R).
import fs from 'node:fs';
import {
  parseFrame, parseTopology, messageType, framePositionsOffset, MSG_FRAME, MSG_TOPOLOGY, FLAG_Q16,
  FLAG_Q16_CHANGES, FLAG_Q16_RESIDUALS, TOPOLOGY_COMPACT,
} from '../../web/protocol.js';

function* messages(path, type) {
  const b = fs.readFileSync(path);
  for (let o = 0; o < b.length;) {
    const n = b.readUInt32LE(o);
    const m = b.buffer.slice(b.byteOffset + o + 4, b.byteOffset + o + 4 + n);
    o += 4 + n;
    if (messageType(m) === type) yield m;
  }
}

function* frames(path) {
  for (const m of messages(path, MSG_FRAME)) yield [m, parseFrame(m)];
}

const topology = (path) => {
  const m = messages(path, MSG_TOPOLOGY).next().value;
  return { compact: (new DataView(m).getUint16(2, true) & TOPOLOGY_COMPACT) !== 0, ...parseTopology(m) };
};

const [refPath, compactPath] = process.argv.slice(2);
const ref = new Map();
for (const [, f] of frames(refPath)) ref.set(f.step, Float32Array.from(f.positions));
const out = { frames: 0, changes: 0, residuals: 0, common: 0, worstSteps: 0 };
for (const [m, f] of frames(compactPath)) {
  out.frames++;
  if (f.flags & FLAG_Q16_CHANGES) out.changes++;
  if (f.flags & FLAG_Q16_RESIDUALS) out.residuals++;
  const r = ref.get(f.step);
  if (!r || !(f.flags & FLAG_Q16)) continue;
  out.common++;
  const step = new Float32Array(m, framePositionsOffset(m) + 12, 3); // the grid's step per axis
  for (let k = 0; k < r.length; k++) {
    const e = Math.abs(r[k] - f.positions[k]) / step[k % 3];
    if (e > out.worstSteps) out.worstSteps = e;
  }
}
const [a, b] = [topology(refPath), topology(compactPath)];
out.topologyCompact = b.compact;
out.sameBonds = a.bonds.length === b.bonds.length && a.bonds.every((v, k) => v === b.bonds[k]);
out.crackWorst = 0;
for (let k = 0; k < a.cracks.length; k++) {
  out.crackWorst = Math.max(out.crackWorst, Math.abs(a.cracks[k] - b.cracks[k]) / a.radius);
}
console.log(JSON.stringify(out));
