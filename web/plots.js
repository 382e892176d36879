// Time series (energy ledger, fragment count) and the fragment mass distribution F(m), drawn
// with uPlot (loaded as a global from node_modules/uplot/dist/uPlot.iife.min.js).

/* global uPlot */

// Stroke colours of the energy series, in the order of the scalar table's energies.
const ENERGY_STROKES = ['#d62728', '#1f77b4', '#2ca02c', '#9467bd', '#ff7f0e', '#8c564b', '#e377c2', '#17becf', '#bcbd22', '#7f7f7f'];

// The energies plotted before a topology has listed the scalars (docs/protocol.md).
const DEFAULT_ENERGIES = [
  { name: 'kinetic', label: 'kinetic' },
  { name: 'elastic', label: 'elastic' },
  { name: 'work', label: 'load work' },
  { name: 'dissipated', label: 'dissipated' },
  { name: 'released', label: 'released (broken bonds)' },
];

const fmt = (v) => (v == null ? '–' : Math.abs(v) >= 1e4 || (Math.abs(v) < 1e-3 && v !== 0) ? v.toExponential(2) : +v.toPrecision(4));

// The plot area fills its box minus the title and legend that uPlot adds around it.
export function sizeOf(el, u) {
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

/**
 * Sizes a plot to its box once its title and legend are laid out at its width (next frame), and
 * not while the box is hidden (its size then is none).
 */
export function fitHeight(el, u) {
  requestAnimationFrame(() => {
    if (el.clientHeight === 0) return;
    u.setSize(sizeOf(el, u));
  });
}

export function axisFont() {
  return { stroke: '#4b5563', grid: { stroke: '#e5e7eb', width: 1 }, ticks: { stroke: '#d1d5db', width: 1 } };
}

/**
 * Live time series: every energy of the scalar table against t (in R/c), and the fragment
 * count with M_max/M_tot. Scalars are read by name, from frames (`push`) or from the rows of
 * GET /api/runs/{id}/series (`setSeries`).
 */
export class SeriesPlots {
  constructor(energyEl, fragEl) {
    this.energyEl = energyEl;
    this.fragEl = fragEl;
    this.energies = DEFAULT_ENERGIES;
    this.energyScale = 1; // energies are divided by this (E* for a dimensionless run)
    this.energyUnit = 'J';
    this.reset();
    this.energy = this.energyPlot();
    this.frag = new uPlot({
      ...sizeOf(fragEl),
      title: 'Fragments and largest fragment',
      legend: { live: false },
      scales: { x: { time: false }, ratio: { range: [0, 1] } },
      series: [{ label: 't', value: (u, v) => fmt(v) },
        { label: 'fragments', stroke: '#111827', width: 1.5, value: (u, v) => (v == null ? '–' : v) },
        { label: 'M_max/M_tot', stroke: '#0ea5e9', width: 1.5, scale: 'ratio', value: (u, v) => fmt(v) }],
      axes: [xAxis(), { ...axisFont(), size: 50 },
        { ...axisFont(), scale: 'ratio', side: 1, size: 45, grid: { show: false } }],
    }, this.fragData(), fragEl);
    new ResizeObserver(() => this.resize()).observe(energyEl);
    this.resize();
  }

  energyPlot() {
    return new uPlot({
      ...sizeOf(this.energyEl),
      title: `Energy ledger (${this.energyUnit})`,
      legend: { live: false },
      cursor: { drag: { x: true, y: false } },
      scales: { x: { time: false } },
      series: [{ label: 't', value: (u, v) => fmt(v) },
        ...this.energies.map((e, k) => ({
          label: e.label, stroke: ENERGY_STROKES[k % ENERGY_STROKES.length], width: 1.5, value: (u, v) => fmt(v),
        }))],
      axes: [xAxis(), { ...axisFont(), size: 60, values: (u, v) => v.map(fmt) }],
    }, this.energyData(), this.energyEl);
  }

  /**
   * The scalar table of a topology (`parseTopology(...).scalarFields`): the energy plot shows
   * its energies (group `energy`), in its order; rebuilt only if they differ from those shown.
   */
  setScalarFields(fields) {
    const energies = fields.filter((f) => f.group === 'energy').map((f) => ({ name: f.name, label: f.label }));
    const same = energies.length === this.energies.length && energies.every((e, k) => e.name === this.energies[k].name);
    if (same || energies.length === 0) return;
    this.energies = energies;
    this.reset();
    this.energy.destroy();
    this.energy = this.energyPlot();
    this.resize();
  }

  /**
   * Energies in units of `scale`, labelled `unit` (E* for a dimensionless run, else J); the
   * plot is rebuilt (and its data dropped) only when the unit changes.
   */
  setEnergyUnit(scale, unit) {
    if (unit === this.energyUnit && scale === this.energyScale) return;
    this.energyScale = scale;
    this.energyUnit = unit;
    this.reset();
    this.energy.destroy();
    this.energy = this.energyPlot();
    this.resize();
  }

  reset() {
    this.cols = { t: [], frags: [], ratio: [] };
    for (const e of this.energies) this.cols[e.name] = [];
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
    const need = ['t', 'n_fragments', 'm_max_over_m_tot', ...this.energies.map((e) => e.name)];
    if (!need.every((c) => c in at) || !(transitTime > 0)) return false;
    this.reset();
    for (const r of rows) {
      const values = Object.fromEntries(columns.map((c, i) => [c, r[i]]));
      this.append(r[at.t] / transitTime, values);
    }
    this.source = 'api';
    return true;
  }

  energyData() {
    return [this.cols.t, ...this.energies.map((e) => this.cols[e.name])];
  }

  fragData() {
    return [this.cols.t, this.cols.frags, this.cols.ratio];
  }

  /** One point of every series at `tNat`, from scalars by name; older times are ignored. */
  append(tNat, scalars) {
    if (!(tNat > this.lastT)) return;
    this.lastT = tNat;
    const c = this.cols;
    c.t.push(tNat);
    const k = this.energyScale;
    for (const e of this.energies) c[e.name].push(scalars[e.name] == null ? null : scalars[e.name] / k);
    c.frags.push(scalars.n_fragments);
    c.ratio.push(scalars.m_max_over_m_tot);
    this.dirty = true;
  }

  /** Adds one frame's scalars (by name, `parseFrame(...).scalars`) at `tNat` (in R/c). */
  push(tNat, scalars) {
    if (this.source === 'api' || !(tNat > this.lastT)) return;
    this.source = 'stream';
    this.append(tNat, scalars);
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

function xAxis() {
  return { label: 't / (R/c)', ...axisFont(), values: (u, v) => v.map(fmt) };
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
