// The study view: one sweep (GET /api/sweeps/{id}) in the centre of the page, filling in as its
// runs finish: M_max/M_tot and Mbar/M_tot against the swept value with the seeds' spread, F(m)
// at chosen values, x_c and the exponents once the analysis is served, and every point in a
// table. A click on a point (in a plot or the table) opens its run, or shows its row for a
// sweep imported from CLI sweep files (no run behind it).

import { CurvePlot, MassOverlay } from './study_plots.js';

const $ = (id) => document.getElementById(id);
const POLL_MS = 700;
const fmt = (v) => (v == null ? '–' : Math.abs(v) >= 1e4 || (Math.abs(v) < 1e-3 && v !== 0) ? Number(v).toExponential(2) : +Number(v).toPrecision(4));
const pm = (e) => (e ? `${fmt(e.value)} ± ${fmt(e.err)}` : '–');

export class StudyView {
  /** `openRun(id)`: what a click on a point with a run does. */
  constructor(openRun) {
    this.openRun = openRun;
    this.id = null;
    this.sweep = null;
    this.timer = null;
    this.chosen = null; // the values whose F(m) is shown (null: chosen automatically)
    this.polls = 0;
    this.mMax = new CurvePlot($('study-mmax'), 'm_max', 'M_max / M_tot', (p) => this.pick(p));
    this.mBar = new CurvePlot($('study-mbar'), 'mbar', 'M̄ / M_tot', (p) => this.pick(p));
    this.fm = new MassOverlay($('study-fm'));
    $('study-close').addEventListener('click', () => this.close());
  }

  get open() { return this.id !== null; }

  async show(id) {
    this.id = id;
    this.sweep = null;
    this.chosen = null;
    this.polls = 0;
    $('study-row').textContent = '';
    document.getElementById('center').classList.add('studying');
    $('study').hidden = false;
    await this.refresh();
  }

  close() {
    clearTimeout(this.timer);
    this.id = null;
    $('study').hidden = true;
    document.getElementById('center').classList.remove('studying');
    const u = new URL(location.href);
    u.searchParams.delete('sweep');
    history.replaceState(null, '', u);
  }

  /** Fetches the sweep and draws it; polls again while it has runs to go. */
  async refresh() {
    clearTimeout(this.timer);
    const id = this.id;
    if (!id) return;
    let sweep = null;
    try {
      const r = await fetch(`/api/sweeps/${encodeURIComponent(id)}`);
      sweep = r.ok ? await r.json() : null;
      if (!r.ok) $('study-title').textContent = `sweep ${id}: HTTP ${r.status}`;
    } catch (e) {
      $('study-title').textContent = `sweep ${id}: ${e}`;
    }
    if (id !== this.id) return;
    this.polls++;
    if (sweep) this.draw(sweep);
    if (!sweep || sweep.state === 'queued' || sweep.state === 'running') {
      this.timer = setTimeout(() => this.refresh(), POLL_MS);
    }
  }

  draw(sweep) {
    this.sweep = sweep;
    const done = sweep.counts ? sweep.counts.completed : 0;
    $('study-title').textContent = `sweep ${sweep.id} — ${sweep.field} over ${sweep.values.length} values × ${sweep.seeds.length} seeds`;
    $('study-state').textContent = `${sweep.state} · ${done} / ${sweep.runs} runs completed${sweep.source ? ` · imported from ${sweep.source}` : ''}`;
    $('study-progress-fill').style.width = `${100 * (sweep.progress || 0)}%`;
    this.mMax.set(sweep.curves, sweep.points, sweep.seeds);
    this.mBar.set(sweep.curves, sweep.points, sweep.seeds);
    this.drawMassChoices(sweep);
    this.drawAnalysis(sweep);
    this.drawTable(sweep);
  }

  /** The values whose F(m) is overlaid: chosen ones, else the lowest, middle and highest. */
  fmValues(sweep) {
    // Values where some run broke (F(m) leaves each run's largest fragment out).
    const have = sweep.mass_distributions.filter((d) => d.bins.length).map((d) => d.value);
    if (this.chosen) return have.filter((v) => this.chosen.includes(v));
    if (have.length <= 3) return have;
    return [have[0], have[Math.floor(have.length / 2)], have[have.length - 1]];
  }

  drawMassChoices(sweep) {
    const shown = this.fmValues(sweep);
    const box = $('study-fm-values');
    box.replaceChildren();
    for (const d of sweep.mass_distributions) {
      const l = document.createElement('label');
      const c = document.createElement('input');
      c.type = 'checkbox';
      c.value = d.value;
      c.checked = shown.includes(d.value);
      c.addEventListener('change', () => {
        this.chosen = [...box.querySelectorAll('input:checked')].map((i) => Number(i.value));
        this.drawMassChoices(this.sweep);
      });
      l.append(c, ` ${fmt(d.value)}`);
      box.append(l);
    }
    const label = (d) => `${sweep.field} = ${fmt(d.value)}`;
    this.fm.set(sweep.mass_distributions.filter((d) => shown.includes(d.value)), label);
  }

  drawAnalysis(sweep) {
    const el = $('study-analysis');
    el.replaceChildren();
    if (!sweep.analysis) {
      el.textContent = sweep.analysis_note || '';
      return;
    }
    for (const d of sweep.analysis.datasets || []) {
      const head = document.createElement('div');
      head.className = 'study-fit';
      const exps = Object.entries(d.exponents || {}).map(([k, e]) => `${k} = ${pm(e)}`);
      const taus = (d.tau || []).map(([t, e]) => `τ(${fmt(t.load)}) = ${pm(e)}`);
      head.textContent = [`${d.kind}, N = ${d.n_nodes}, ${d.n_runs} runs`, `x_c = ${pm(d.x_c)}`, ...exps, ...taus].join(' · ');
      el.append(head);
      const checks = document.createElement('ul');
      checks.className = 'study-checks';
      for (const c of d.checks || []) {
        const li = document.createElement('li');
        li.className = c.passed ? 'pass' : 'fail';
        li.textContent = `${c.passed ? '✓' : '✗'} ${c.name}`;
        li.title = c.detail;
        checks.append(li);
      }
      el.append(checks);
    }
  }

  drawTable(sweep) {
    const body = $('study-points');
    body.replaceChildren();
    sweep.points.forEach((p, i) => {
      const tr = document.createElement('tr');
      tr.dataset.index = i;
      for (const v of [fmt(p.value), p.seed, p.state || 'not submitted', fmt(p.m_max), fmt(p.mbar), p.n_fragments ?? '–']) {
        const td = document.createElement('td');
        td.textContent = v;
        tr.append(td);
      }
      tr.title = p.run ? `open run ${p.run}` : p.row ? 'show its row' : '';
      tr.addEventListener('click', () => this.pick(p));
      body.append(tr);
    });
  }

  /** A point was clicked: open its run, or show its row. */
  pick({ value, seed }) {
    const p = this.sweep?.points.find((q) => q.value === value && q.seed === seed);
    if (!p) return;
    if (p.run && p.state !== 'removed') {
      this.close();
      this.openRun(p.run);
    } else if (p.row) {
      $('study-row').textContent = Object.entries(p.row).map(([k, v]) => `${k} = ${v}`).join('   ');
    } else {
      $('study-row').textContent = `${this.sweep.field} = ${fmt(value)}, seed ${seed}: ${p.error || 'no run yet'}`;
    }
  }

  /** For the test hooks. */
  describe() {
    const s = this.sweep;
    return {
      id: this.id, state: s?.state ?? null, polls: this.polls, drawn: this.mMax.drawn,
      values: this.mMax.values.slice(), analysis: !!s?.analysis, fmShown: this.fm.shown.slice(),
      row: $('study-row').textContent,
    };
  }
}
