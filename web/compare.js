// Two runs side by side (`?compare=A,B`): their energies and fragment curves against t on
// shared axes (A solid, B dashed), their F(m) overlaid, their Figure 3 pictures next to each
// other, and the fields in which their configs differ.

/* global uPlot */

import { sizeOf, fitHeight, axisFont, massDistribution } from './plots.js';
import { MassOverlay } from './study_plots.js';
import { energyUnit } from './units.js';

const $ = (id) => document.getElementById(id);
const fmt = (v) => (v == null ? '–' : Math.abs(v) >= 1e4 || (Math.abs(v) < 1e-3 && v !== 0) ? v.toExponential(2) : +v.toPrecision(4));
const ENERGIES = [['kinetic', '#d62728'], ['elastic', '#1f77b4'], ['dissipated', '#9467bd']];

/** Curves of two runs against t on one x axis (the union of their times, gaps spanned). */
class TimeOverlay {
  constructor(el, title) {
    this.el = el;
    this.title = title;
    this.plot = null;
    this.lines = 0;
    new ResizeObserver(() => this.plot && fitHeight(this.el, this.plot)).observe(el);
  }

  /** `curves`: [{label, stroke, dash, scale, t: [...], y: [...]}, ...]; `scales`: extra y scales. */
  set(curves, scales = {}) {
    if (this.plot) this.plot.destroy();
    const xs = [...new Set(curves.flatMap((c) => c.t))].sort((a, b) => a - b);
    const data = [xs, ...curves.map((c) => {
      const at = new Map(c.t.map((t, i) => [t, c.y[i]]));
      return xs.map((x) => (at.has(x) ? at.get(x) : null));
    })];
    const series = [{ label: 't' }, ...curves.map((c) => ({
      label: c.label, stroke: c.stroke, dash: c.dash, width: 1.5, spanGaps: true, scale: c.scale || 'y',
      value: (u, v) => fmt(v),
    }))];
    const axes = [{ label: 't / (R/c)', ...axisFont(), values: (u, v) => v.map(fmt) }, { ...axisFont(), size: 55, values: (u, v) => v.map(fmt) }];
    for (const name of Object.keys(scales)) axes.push({ ...axisFont(), scale: name, side: 1, grid: { show: false }, size: 45 });
    this.plot = new uPlot({
      ...sizeOf(this.el), title: this.title, legend: { live: false },
      scales: { x: { time: false }, ...scales }, series, axes,
    }, data, this.el);
    fitHeight(this.el, this.plot);
    this.lines = curves.length;
  }
}

/** A run's status (with config and summary) and its series; null parts where missing. */
async function fetchRun(id) {
  const get = async (p) => {
    try {
      const r = await fetch(p);
      return r.ok ? await r.json() : null;
    } catch { return null; }
  };
  const status = await get(`/api/runs/${encodeURIComponent(id)}`);
  const series = await get(`/api/runs/${encodeURIComponent(id)}/series`);
  return { id, status, series };
}

/** A column of a run's series, t in R/c. */
function column(run, name, scale = 1) {
  const cols = run.series?.columns || [];
  const ti = cols.indexOf('t');
  const ci = cols.indexOf(name);
  const transit = run.status?.summary?.natural_units?.transit_time || 1;
  if (ti < 0 || ci < 0) return { t: [], y: [] };
  const rows = run.series.rows;
  return { t: rows.map((r) => r[ti] / transit), y: rows.map((r) => (r[ci] == null ? null : r[ci] / scale)) };
}

/** The fields of two configs that differ: [path, a, b]. */
function configDifferences(a, b, prefix = '') {
  const out = [];
  for (const k of new Set([...Object.keys(a || {}), ...Object.keys(b || {})])) {
    const [x, y] = [a?.[k], b?.[k]];
    if (x && y && typeof x === 'object' && typeof y === 'object') out.push(...configDifferences(x, y, `${prefix}${k}.`));
    else if (JSON.stringify(x ?? null) !== JSON.stringify(y ?? null)) out.push([`${prefix}${k}`, x, y]);
  }
  return out;
}

export class CompareView {
  constructor() {
    this.ids = null;
    this.energy = new TimeOverlay($('compare-energy'), 'Energies');
    this.frags = new TimeOverlay($('compare-frags'), 'Fragments and M_max/M_tot');
    this.fm = new MassOverlay($('compare-fm'), 'F(m), log bins / bin width');
    $('compare-close').addEventListener('click', () => this.close());
  }

  get open() { return this.ids !== null; }

  async show(a, b) {
    this.ids = [a, b];
    document.getElementById('center').classList.add('comparing');
    $('compare').hidden = false;
    const u = new URL(location.href);
    u.searchParams.set('compare', `${a},${b}`);
    history.replaceState(null, '', u);
    $('compare-title').textContent = `run A ${a} against run B ${b}`;
    const runs = await Promise.all([fetchRun(a), fetchRun(b)]);
    if (this.ids?.[0] !== a || this.ids?.[1] !== b) return;
    this.draw(runs);
  }

  close() {
    this.ids = null;
    $('compare').hidden = true;
    document.getElementById('center').classList.remove('comparing');
    const u = new URL(location.href);
    u.searchParams.delete('compare');
    history.replaceState(null, '', u);
  }

  draw(runs) {
    const [a, b] = runs;
    // Energies in E* when both runs are dimensionless with the same E*, else in J.
    const ua = energyUnit(a.status?.config), ub = energyUnit(b.status?.config);
    const unit = ua.unit === ub.unit && ua.scale === ub.scale ? ua : { scale: 1, unit: 'J' };
    this.energy.title = `Energies (${unit.unit}): A solid, B dashed`;
    const energy = [];
    const frags = [];
    runs.forEach((r, k) => {
      const tag = k ? 'B' : 'A';
      const dash = k ? [6, 4] : undefined;
      for (const [name, stroke] of ENERGIES) energy.push({ label: `${tag} ${name}`, stroke, dash, ...column(r, name, unit.scale) });
      frags.push({ label: `${tag} fragments`, stroke: '#111827', dash, ...column(r, 'n_fragments') });
      frags.push({ label: `${tag} M_max/M_tot`, stroke: '#0ea5e9', dash, scale: 'ratio', ...column(r, 'm_max_over_m_tot') });
    });
    this.energy.set(energy);
    this.frags.set(frags, { ratio: { range: [0, 1] } });
    const dist = runs.map((r, k) => {
      const d = massDistribution(r.status?.summary?.fragment_masses || []);
      return { value: k ? 'B' : 'A', bins: d.x.map((x, i) => [x, d.y[i]]) };
    });
    this.fm.set(dist, (d) => `run ${d.value}`);
    runs.forEach((r, k) => {
      const img = $(k ? 'compare-fig-b' : 'compare-fig-a');
      img.src = r.status ? `/api/runs/${encodeURIComponent(r.id)}/figure3.svg` : '';
      img.alt = `Figure 3 of run ${r.id}`;
      const s = r.status?.summary;
      $(k ? 'compare-cap-b' : 'compare-cap-a').textContent = r.status
        ? `${k ? 'B' : 'A'} ${r.id}: ${s ? `${s.n_fragments} fragments, M_max/M_tot ${fmt(s.m_max_over_m_tot)}` : r.status.state}`
        : `${k ? 'B' : 'A'} ${r.id}: not found`;
    });
    const diffs = configDifferences(a.status?.config, b.status?.config);
    $('compare-diff').textContent = diffs.length
      ? 'configs differ in: ' + diffs.map(([p, x, y]) => `${p} ${JSON.stringify(x ?? null)} / ${JSON.stringify(y ?? null)}`).join(' · ')
      : 'the same config';
    this.shown = { energyLines: this.energy.lines, fragLines: this.frags.lines, fm: this.fm.shown.slice(), diffs: diffs.map((d) => d[0]) };
  }

  describe() {
    return { ids: this.ids, ...(this.shown || {}) };
  }
}
