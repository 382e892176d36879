// The page's own cost per frame, for tests/browser/frame_cost.mjs: main-thread time to decode
// one frame message and to upload it (the render with new positions less the same render
// without), apart from rasterisation (the wait for a one-pixel readPixels, which returns only
// once the GPU process, with SwiftShader a software rasteriser, has drawn the frame).

import { parseFrame } from './protocol.js';

const median = (xs) => xs.slice().sort((a, b) => a - b)[Math.floor(xs.length / 2)];

/** Medians over `reps` rounds of decoding `buf` and drawing it in `view` (ms). */
export function measureFrameCost(view, buf, scalarNames, reps = 30) {
  const gl = view.renderer.getContext();
  const pixel = new Uint8Array(4);
  const finish = () => gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, pixel);
  const decode = [], withUpload = [], without = [], raster = [];
  view.render(true);
  finish();
  for (let i = 0; i < reps; i++) {
    const t0 = performance.now();
    const f = parseFrame(buf, scalarNames);
    const t1 = performance.now();
    view.setPositions(f.positions);
    view.render(true);
    const t2 = performance.now();
    finish();
    const t3 = performance.now();
    view.render(true);
    const t4 = performance.now();
    finish();
    const t5 = performance.now();
    decode.push(t1 - t0);
    withUpload.push(t2 - t1);
    without.push(t4 - t3);
    raster.push(t5 - t4);
  }
  const d = median(decode), u = Math.max(0, median(withUpload) - median(without));
  return {
    nodes: view.topo?.n ?? 0, bytes: buf.byteLength, reps,
    decodeMs: d, uploadMs: u, decodeUploadMs: d + u,
    renderMainThreadMs: median(without), rasterMs: median(raster),
  };
}
