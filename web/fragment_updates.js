// New fragment ids reach the 3D view at most every APPLY_MS (re-sorting 10^5 triangles per
// frame would cost more than the frame), and at once when asked (a key or final frame, a replay
// frame).

const APPLY_MS = 150;

export class FragmentUpdates {
  constructor(view, run) {
    this.view = view;
    this.run = run;
    this.clear();
  }

  clear() {
    this.pending = false;
    this.appliedAt = -Infinity;
  }

  /** The run's fragment ids changed. */
  request() { this.pending = true; }

  /** Recolours the view by the run's fragment ids if they changed since. */
  apply() {
    if (!this.pending || !this.run.topo) return;
    this.pending = false;
    this.appliedAt = performance.now();
    this.view.setFragments(this.run.fragIds, this.run.findLargest());
  }

  /** Called once per animation frame. */
  applyIfDue(now) {
    if (this.pending && now - this.appliedAt >= APPLY_MS) this.apply();
  }
}
