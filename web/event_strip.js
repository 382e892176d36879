// The strip of crack events under the replay slider: a tick per nucleation, merger and
// separation at its time, on the slider's time axis, one lane per kind. Clicking one shows the first stored frame
// at or after its time, the first one in which its break is seen.

import { EVENT_STYLE, markedEvents } from './event_kinds.js';

const $ = (id) => document.getElementById(id);

export class EventStrip {
  /** `jump(k)`: shows replay frame k. */
  constructor(jump) {
    this.jump = jump;
    this.box = $('event-strip');
    this.ticks = $('event-ticks');
    for (const { color, label } of Object.values(EVENT_STYLE)) {
      const dot = document.createElement('i');
      dot.style.background = color;
      $('event-legend').append(dot, label);
    }
    this.clear();
    window.addEventListener('resize', () => this.align());
  }

  clear() {
    this.events = [];
    this.frames = [];
    this.ticks.textContent = '';
    this.box.hidden = true;
  }

  /**
   * Draws `events` (events.json's, times in s) over replay frames `frames` (times `t` in R/c)
   * of a run with transit time `transit` (s).
   */
  set(events, frames, transit) {
    this.clear();
    if (!Array.isArray(events) || frames.length < 2 || !(transit > 0)) return;
    this.frames = frames;
    this.events = markedEvents(events).map((e) => ({ ...e, t: e.time / transit }));
    const t0 = frames[0].t, t1 = frames[frames.length - 1].t;
    const span = t1 > t0 ? t1 - t0 : 1;
    for (const e of this.events) {
      const b = document.createElement('button');
      b.type = 'button';
      b.className = 'event-tick';
      b.dataset.kind = e.kind;
      b.style.left = `${(100 * Math.min(1, Math.max(0, (e.t - t0) / span))).toFixed(3)}%`;
      b.style.background = EVENT_STYLE[e.kind].color;
      b.style.top = `${5 * Object.keys(EVENT_STYLE).indexOf(e.kind)}px`;
      b.title = `${EVENT_STYLE[e.kind].label} of crack ${e.crack} at t ${e.t.toFixed(3)} R/c`;
      b.addEventListener('click', () => this.jump(this.frameAt(e.t)));
      this.ticks.append(b);
    }
    this.box.hidden = this.events.length === 0;
    this.align();
  }

  /** The first stored frame at or after time `t` (R/c), or the last one. */
  frameAt(t) {
    const k = this.frames.findIndex((f) => f.t >= t - 1e-9);
    return k < 0 ? this.frames.length - 1 : k;
  }

  /** Puts the strip under the slider, at its width. */
  align() {
    const slider = $('replay-slider');
    if (this.box.hidden || !slider.offsetWidth) return;
    const left = slider.getBoundingClientRect().left - this.box.parentElement.getBoundingClientRect().left;
    this.ticks.style.marginLeft = `${left}px`;
    this.ticks.style.width = `${slider.offsetWidth}px`;
  }
}
