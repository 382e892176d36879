// The study view's plots (uPlot): M_max/M_tot and Mbar/M_tot against the swept value (the mean
// over the seeds with its standard error, and every seed's run as a point: the spread), and
// F(m) of chosen values overlaid on log axes. A click on a seed's point picks that point.

/* global uPlot */

import { sizeOf, fitHeight, axisFont } from './plots.js';

const SEED_COLOURS = ['#1f77b4', '#ff7f0e', '#2ca02c', '#d62728', '#9467bd', '#8c564b', '#e377c2', '#17becf', '#bcbd22', '#7f7f7f'];
const FM_COLOURS = ['#111827', '#2563eb', '#dc2626', '#16a34a', '#9333ea', '#ea580c'];
const fmt = (v) => (v == null ? '–' : Math.abs(v) >= 1e4 || (Math.abs(v) < 1e-3 && v !== 0) ? v.toExponential(2) : +v.toPrecision(4));
const logTicks = (u, v) => v.map((x) => (x == null ? '' : x.toExponential(0)));

/**
 * One observable (`key`: `m_max` or `mbar`) against the swept value: a series per seed (its
 * runs as points, no line), the mean and mean +- error.
 */
export class CurvePlot {
  constructor(el, key, title, onPick) {
    this.el = el;
    this.key = key;
    this.title = title;
    this.onPick = onPick;
    this.seeds = [];
    this.values = [];
    this.plot = null;
    this.build([]);
    new ResizeObserver(() => fitHeight(this.el, this.plot)).observe(el);
    el.addEventListener('click', (ev) => {
      const p = this.pointAtClient(ev.clientX, ev.clientY);
      if (p) this.onPick(p);
    });
  }

  build(seeds) {
    if (this.plot) this.plot.destroy();
    this.seeds = seeds;
    const series = [{ label: 'value', value: (u, v) => fmt(v) },
      { label: 'mean', stroke: '#111827', width: 2, spanGaps: true, value: (u, v) => fmt(v), points: { show: false } },
      { label: '+err', stroke: '#9ca3af', width: 1, dash: [4, 3], spanGaps: true, points: { show: false }, value: (u, v) => fmt(v) },
      { label: '-err', stroke: '#9ca3af', width: 1, dash: [4, 3], spanGaps: true, points: { show: false }, value: (u, v) => fmt(v) }];
    seeds.forEach((s, k) => series.push({
      label: `seed ${s}`, stroke: SEED_COLOURS[k % SEED_COLOURS.length], width: 0, paths: () => null,
      points: { show: true, size: 8, fill: SEED_COLOURS[k % SEED_COLOURS.length] }, value: (u, v) => fmt(v),
    }));
    this.plot = new uPlot({
      ...sizeOf(this.el),
      title: this.title,
      legend: { live: false },
      cursor: { drag: { x: false, y: false } },
      scales: { x: { time: false } },
      series,
      axes: [{ ...axisFont(), values: (u, v) => v.map(fmt) }, { ...axisFont(), size: 60, values: (u, v) => v.map(fmt) }],
    }, series.map(() => []), this.el);
    fitHeight(this.el, this.plot);
  }

  /**
   * `curves` and `points` of GET /api/sweeps/{id}. Each seed's points are drawn a little
   * beside the value (seeds side by side), so that runs of equal results stay apart.
   */
  set(curves, points, seeds) {
    if (seeds.join() !== this.seeds.join()) this.build(seeds);
    const values = curves.map((c) => c.value);
    this.values = values;
    // Seeds a twentieth of the axis apart, and all of them within half the gap between values.
    const span = values.length > 1 ? values[values.length - 1] - values[0] : Math.abs(values[0] || 1);
    const gap = Math.min(span, ...values.slice(1).map((v, i) => v - values[i]));
    const step = Math.min(0.05 * span, (0.5 * gap) / Math.max(1, seeds.length));
    this.offsets = seeds.map((_, k) => step * (k - (seeds.length - 1) / 2));
    const xs = [...new Set(values.flatMap((v) => [v, ...this.offsets.map((o) => v + o)]))].sort((a, b) => a - b);
    const at = (pairs) => { const m = new Map(pairs); return xs.map((x) => (m.has(x) ? m.get(x) : null)); };
    const mean = curves.map((c) => c[this.key]?.[0] ?? null);
    const err = curves.map((c) => c[this.key]?.[1] ?? 0);
    const band = (sign) => at(values.map((v, i) => [v, mean[i] == null ? null : mean[i] + sign * err[i]]));
    const data = [xs, at(values.map((v, i) => [v, mean[i]])), band(1), band(-1)];
    seeds.forEach((s, k) => {
      data.push(at(values.map((v) => {
        const p = points.find((q) => q.value === v && q.seed === s && q[this.key] != null);
        return [v + this.offsets[k], p ? p[this.key] : null];
      })));
    });
    this.data = data;
    this.plot.setData(data);
  }

  /** Points drawn: seed points with a value. */
  get drawn() {
    if (!this.data) return 0;
    return this.data.slice(4).reduce((n, ys) => n + ys.filter((y) => y != null).length, 0);
  }

  /** The page coordinates of the point (value, seed), or null if it is not drawn. */
  clientPosition(value, seed) {
    const k = this.seeds.indexOf(seed);
    if (k < 0 || !this.data) return null;
    const x = value + this.offsets[k];
    const i = this.data[0].indexOf(x);
    const y = this.data[4 + k]?.[i];
    if (i < 0 || y == null) return null;
    const box = this.plot.over.getBoundingClientRect();
    return { x: box.left + this.plot.valToPos(x, 'x'), y: box.top + this.plot.valToPos(y, 'y') };
  }

  /** The seed point nearest to a click (within 10 px): {value, seed}. */
  pointAtClient(cx, cy) {
    let best = null;
    let bestD = 10;
    this.values.forEach((v) => this.seeds.forEach((s) => {
      const p = this.clientPosition(v, s);
      if (!p) return;
      const d = Math.hypot(p.x - cx, p.y - cy);
      if (d < bestD) { bestD = d; best = { value: v, seed: s }; }
    }));
    return best;
  }
}

/** F(m) of several values on shared log axes: `set([{value, bins: [[m, F], ...]}, ...])`. */
export class MassOverlay {
  constructor(el, title = 'F(m) at the chosen values') {
    this.el = el;
    this.title = title;
    this.plot = null;
    this.shown = [];
    this.build([]);
    new ResizeObserver(() => fitHeight(this.el, this.plot)).observe(el);
  }

  build(labels) {
    if (this.plot) this.plot.destroy();
    const series = [{ label: 'm/M_tot' }, ...labels.map((l, k) => ({
      label: l, stroke: FM_COLOURS[k % FM_COLOURS.length], width: 1.5, spanGaps: true,
      points: { show: true, size: 5, fill: FM_COLOURS[k % FM_COLOURS.length] },
    }))];
    this.plot = new uPlot({
      ...sizeOf(this.el),
      title: this.title,
      legend: { live: false },
      scales: { x: { time: false, distr: 3, log: 10 }, y: { distr: 3, log: 10 } },
      series,
      axes: [{ label: 'm / M_tot', ...axisFont(), values: logTicks }, { ...axisFont(), size: 55, values: logTicks }],
    }, series.map(() => []), this.el);
    fitHeight(this.el, this.plot);
    this.labels = labels;
  }

  set(distributions, label) {
    const labels = distributions.map(label);
    if (labels.join('|') !== (this.labels || []).join('|')) this.build(labels);
    const xs = [...new Set(distributions.flatMap((d) => d.bins.map((b) => b[0])))].sort((a, b) => a - b);
    const data = [xs, ...distributions.map((d) => {
      const at = new Map(d.bins.map((b) => [b[0], b[1]]));
      return xs.map((x) => at.get(x) ?? null);
    })];
    this.shown = distributions.map((d) => d.value);
    this.plot.setData(data);
  }
}
