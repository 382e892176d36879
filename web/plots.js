// Time series (energy ledger, fragment count) and the fragment mass distribution F(m), drawn
// with uPlot (loaded as a global from node_modules/uplot/dist/uPlot.iife.min.js).

/* global uPlot */

const ENERGY_SERIES = [
  { key: 'kinetic', label: 'kinetic', stroke: '#d62728' },
  { key: 'elastic', label: 'elastic', stroke: '#1f77b4' },
  { key: 'work', label: 'work', stroke: '#2ca02c' },
  { key: 'dissipated', label: 'dissipated', stroke: '#9467bd' },
  { key: 'released', label: 'released', stroke: '#ff7f0e' },
];

const fmt = (v) => (v == null ? '–' : Math.abs(v) >= 1e4 || (Math.abs(v) < 1e-3 && v !== 0) ? v.toExponential(2) : +v.toPrecision(4));

// The plot area fills its box minus the title and legend that uPlot adds around it.
function sizeOf(el, u) {
  let extra = 0;
  if (u) {
    for (const sel of ['.u-title', '.u-legend']) {
      const e = u.root.querySelector(sel);
      if (e) extra += e.offsetHeight;
    }
  } else {
    extra = 50;
  }
  return { width: Math.max(200, el.clientWidth), height: Math.max(90, el.clientHeight - extra - 4) };
}

function axisFont() {
  return { stroke: '#4b5563', grid: { stroke: '#e5e7eb', width: 1 }, ticks: { stroke: '#d1d5db', width: 1 } };
}

/** Live time series: energies against t (in R/c), and the fragment count. */
export class SeriesPlots {
  constructor(energyEl, fragEl) {
    this.energyEl = energyEl;
    this.fragEl = fragEl;
    this.reset();
    const x = { label: 't / (R/c)', ...axisFont(), values: (u, v) => v.map(fmt) };
    this.energy = new uPlot({
      ...sizeOf(energyEl),
      title: 'Energy ledger (J)',
      legend: { live: false },
      cursor: { drag: { x: true, y: false } },
      scales: { x: { time: false } },
      series: [{ label: 't', value: (u, v) => fmt(v) },
        ...ENERGY_SERIES.map((s) => ({ label: s.label, stroke: s.stroke, width: 1.5, value: (u, v) => fmt(v) }))],
      axes: [x, { ...axisFont(), size: 60, values: (u, v) => v.map(fmt) }],
    }, this.energyData(), energyEl);
    this.frag = new uPlot({
      ...sizeOf(fragEl),
      title: 'Fragments and largest fragment',
      legend: { live: false },
      scales: { x: { time: false }, ratio: { range: [0, 1] } },
      series: [{ label: 't', value: (u, v) => fmt(v) },
        { label: 'fragments', stroke: '#111827', width: 1.5, value: (u, v) => (v == null ? '–' : v) },
        { label: 'M_max/M_tot', stroke: '#0ea5e9', width: 1.5, scale: 'ratio', value: (u, v) => fmt(v) }],
      axes: [x, { ...axisFont(), size: 50 },
        { ...axisFont(), scale: 'ratio', side: 1, size: 45, grid: { show: false } }],
    }, this.fragData(), fragEl);
    new ResizeObserver(() => this.resize()).observe(energyEl);
    this.resize();
  }

  reset() {
    this.cols = { t: [], kinetic: [], elastic: [], work: [], dissipated: [], released: [], frags: [], ratio: [] };
    this.lastT = -Infinity;
    this.dirty = true;
    this.source = null; // 'stream' (frames as they arrived) or 'api' (GET /api/runs/{id}/series)
  }

  /** Points drawn in the energy plot (after the last flush). */
  get points() {
    return this.energy?.data?.[0]?.length ?? 0;
  }

  /**
   * Replaces the data with a run's whole time series, `{columns, rows}` of
   * GET /api/runs/{id}/series (t in s, divided by `transitTime` R/c for the axis).
   * Returns false (and keeps the data) if a column is missing.
   */
  setSeries(columns, rows, transitTime) {
    const at = Object.fromEntries(columns.map((c, i) => [c, i]));
    const need = ['t', 'kinetic', 'elastic', 'work', 'dissipated', 'released', 'n_fragments', 'm_max_over_m_tot'];
    if (!need.every((c) => c in at) || !(transitTime > 0)) return false;
    this.reset();
    const c = this.cols;
    for (const r of rows) {
      const tNat = r[at.t] / transitTime;
      if (!(tNat > this.lastT)) continue;
      this.lastT = tNat;
      c.t.push(tNat);
      c.kinetic.push(r[at.kinetic]);
      c.elastic.push(r[at.elastic]);
      c.work.push(r[at.work]);
      c.dissipated.push(r[at.dissipated]);
      c.released.push(r[at.released]);
      c.frags.push(r[at.n_fragments]);
      c.ratio.push(r[at.m_max_over_m_tot]);
    }
    this.source = 'api';
    return true;
  }

  energyData() {
    return [this.cols.t, ...ENERGY_SERIES.map((s) => this.cols[s.key])];
  }

  fragData() {
    return [this.cols.t, this.cols.frags, this.cols.ratio];
  }

  /** Adds one frame's scalars (time in R/c). Frames at an older time are ignored. */
  push(tNat, f) {
    if (this.source === 'api' || !(tNat > this.lastT)) return;
    this.lastT = tNat;
    this.source = 'stream';
    const c = this.cols;
    c.t.push(tNat);
    c.kinetic.push(f.kinetic);
    c.elastic.push(f.elastic);
    c.work.push(f.work);
    c.dissipated.push(f.dissipated);
    c.released.push(f.released);
    c.frags.push(f.nFragments);
    c.ratio.push(f.mMaxOverMTot);
    this.dirty = true;
  }

  /** Redraws if data arrived (call at a few Hz, not per frame). */
  flush() {
    if (!this.dirty) return;
    this.dirty = false;
    this.energy.setData(this.energyData());
    this.frag.setData(this.fragData());
  }

  resize() {
    this.energy.setSize(sizeOf(this.energyEl, this.energy));
    this.frag.setSize(sizeOf(this.fragEl, this.frag));
  }
}

/**
 * F(m): fragment masses in logarithmic bins (`perDecade` bins per decade), counts divided by the
 * bin width; m in units of the total mass. Empty bins are left out.
 */
export function massDistribution(masses, perDecade = 5) {
  const ms = masses.filter((m) => m > 0);
  if (ms.length === 0) return { x: [], y: [], counts: [] };
  const total = ms.reduce((a, b) => a + b, 0);
  const rel = ms.map((m) => m / total);
  let lo = Infinity, hi = -Infinity;
  for (const m of rel) { if (m < lo) lo = m; if (m > hi) hi = m; }
  const l0 = Math.floor(Math.log10(lo) * perDecade) / perDecade;
  const nb = Math.max(1, Math.ceil((Math.log10(hi) - l0) * perDecade + 1e-9));
  const counts = new Array(nb).fill(0);
  for (const m of rel) {
    const k = Math.min(nb - 1, Math.floor((Math.log10(m) - l0) * perDecade));
    counts[k]++;
  }
  const x = [], y = [], c = [];
  for (let k = 0; k < nb; k++) {
    if (!counts[k]) continue;
    const a = 10 ** (l0 + k / perDecade), b = 10 ** (l0 + (k + 1) / perDecade);
    x.push(Math.sqrt(a * b));
    y.push(counts[k] / (b - a));
    c.push(counts[k]);
  }
  return { x, y, counts: c };
}

/** The log-log F(m) plot, filled at the end of a run from the summary's fragment masses. */
export class MassPlot {
  constructor(el) {
    this.el = el;
    this.points = 0;
    const log = (u, v) => v.map((x) => (x == null ? '' : x.toExponential(0)));
    this.plot = new uPlot({
      ...sizeOf(el),
      title: 'F(m), log bins / bin width',
      legend: { show: false },
      cursor: { show: true, drag: { x: false, y: false } },
      scales: { x: { time: false, distr: 3, log: 10 }, y: { distr: 3, log: 10 } },
      series: [{ label: 'm/M_tot' },
        { label: 'F(m)', stroke: '#111827', width: 1.5, points: { show: true, size: 7, fill: '#111827' } }],
      axes: [{ label: 'm / M_tot', ...axisFont(), values: log }, { ...axisFont(), size: 55, values: log }],
    }, [[], []], el);
    new ResizeObserver(() => this.plot.setSize(sizeOf(this.el, this.plot))).observe(el);
    this.plot.setSize(sizeOf(this.el, this.plot));
  }

  set(masses) {
    const d = massDistribution(masses);
    this.points = d.x.length;
    this.data = d;
    this.plot.setData([d.x, d.y]);
  }

  clear() {
    this.points = 0;
    this.data = null;
    this.plot.setData([[], []]);
  }
}
