// Fragment colours of the 3D view: a fixed palette, the largest fragment in neutral grey.
// Generated from server/palette (the one definition, shared with the recording and
// Figure 3); do not edit: `cargo run -p shellfrag-palette --example palette_js > web/palette.js`.

// Distinct colours for fragments (the largest one is drawn in neutral grey).
export const PALETTE = [
  '#e6194b', '#3cb44b', '#4363d8', '#f58231', '#911eb4', '#42d4f4', '#f032e6', '#bfef45',
  '#469990', '#c47f2c', '#d35f5f', '#a3a32b', '#5b6ee1', '#ffe119', '#b39ddb', '#66d19e',
  '#f7a1c4', '#ffb870', '#8e5bd0', '#1f77b4', '#2ca02c', '#d62728', '#9467bd', '#17becf',
];
export const GREY = '#b9bec7';

/** Palette index of a fragment id (a hash, so a fragment keeps its colour while its id lives). */
export function paletteIndex(id) {
  let h = Math.imul(id >>> 0, 2654435761) >>> 0;
  h = (h ^ (h >>> 15)) >>> 0;
  h = Math.imul(h, 2246822519) >>> 0;
  h = (h ^ (h >>> 13)) >>> 0;
  return h % PALETTE.length;
}
