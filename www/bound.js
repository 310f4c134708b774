// Table II's Cramér–Rao column: the bound of the run on display, computed in a Web Worker
// (bound-worker.js) after a run to the horizon ends, never blocking the page. A new run
// cancels a bound in progress (the worker stops within a chunk of its steps); the state
// (`state.bound`) says which report the bound belongs to, so a stale bound is never shown.
import { spawnWorker } from './util.js';

/**
 * The bound's state for `report`: `{ report, status: 'computing' | 'done' | 'failed' |
 * 'unavailable', progress (0…1 while computing), columns: { [case]: { crlb_pct, efficiency,
 * measures_velocity } }, ms, reused, message }`.
 */
function pending(report) {
  return { report, status: 'computing', progress: 0, columns: null, ms: null, reused: false, message: null };
}

export class BoundSlot {
  /**
   * `changed()` is called whenever `state.bound` changes (to redraw Table II), `progressed()`
   * when only its progress does (to update the line under the tables).
   */
  constructor(state, changed, progressed = changed) {
    this.state = state;
    this.changed = changed;
    this.progressed = progressed;
    /** The page's compiled core, shared with the worker (set once loaded). */
    this.module = null;
    this.worker = null;
    this.busy = false;
    this.id = 0;
  }

  spawn() {
    this.worker = spawnWorker(new URL('./bound-worker.js', import.meta.url), this.module, (data) => this.reply(data), (message) => {
      this.worker = null;
      this.busy = false;
      const b = this.state.bound;
      if (b?.status === 'computing') {
        this.state.bound = { ...b, status: 'failed', message: message || 'the bound worker failed' };
        this.changed();
      }
    });
  }

  /**
   * Forgets the bound on display; a bound in progress stops within a chunk of its steps (the
   * worker, and the last bound it computed, are kept).
   */
  cancel() {
    if (this.busy) {
      this.worker?.postMessage({ type: 'cancel', id: this.id });
      this.busy = false;
    }
    this.id++;
    document.body.dataset.bound = 'none';
    if (this.state.bound) {
      this.state.bound = null;
      this.changed();
    }
  }

  /**
   * Makes the bound follow the report on display: computed for a run at its horizon,
   * cancelled for a partial one (play, step, stop). A worker run's report is that of the
   * scenario it finished with (`state.lastRun`; after a Stop the previous run stays on
   * display, stale); the main-thread Playground's is that of the current scenario. Nothing
   * shows the bound in an embed without the tables: not computed then.
   */
  follow() {
    const s = this.state;
    const r = s.report;
    if (!r || !r.done) {
      if (s.bound || this.busy) this.cancel();
      return;
    }
    if (s.bound?.report === r || !s.view.plots.includes('tables')) return;
    const scenario = s.lastRun?.report === r ? s.lastRun.scenario : s.source === 'pg' ? s.scenario : null;
    if (scenario) this.request(scenario, r);
  }

  /** Computes the bound of `report`, a finished run of `scenario`. */
  request(scenario, report) {
    this.cancel();
    if (!this.worker) this.spawn();
    if (!this.worker) {
      this.state.bound = { ...pending(report), status: 'unavailable', message: 'this browser cannot start a Web Worker' };
      this.changed();
      return;
    }
    this.state.bound = pending(report);
    this.busy = true;
    document.body.dataset.bound = 'computing';
    this.worker.postMessage({ id: this.id, scenario, report: { cases: report.cases.map((c) => ({ case: c.case, theta_hat: c.theta_hat })) } });
    this.changed();
  }

  reply(data) {
    if (data.id !== this.id) return;
    const b = this.state.bound;
    if (data.progress !== undefined) {
      if (b?.status === 'computing') {
        this.state.bound = { ...b, progress: data.progress };
        this.progressed();
      }
      return;
    }
    this.busy = false;
    if (!b) return;
    if (data.error) {
      this.state.bound = { ...b, status: 'failed', message: data.error };
      document.body.dataset.bound = 'failed';
    } else {
      this.state.bound = { ...b, status: 'done', columns: Object.fromEntries(data.columns.map((c) => [c.case, c])), ms: data.ms, reused: data.reused };
      document.body.dataset.bound = 'done';
    }
    this.changed();
  }
}
