// Table II's Cramér–Rao column: the bound of the run on display, computed in a Web Worker
// (bound-worker.js) after a run to the horizon ends, never blocking the page. A new run
// cancels a bound in progress (its worker is terminated and respawned); the state
// (`state.bound`) says which report the bound belongs to, so a stale bound is never shown.

/**
 * The bound's state for `report`: `{ report, status: 'computing' | 'done' | 'failed' |
 * 'unavailable', columns: { [case]: { crlb_pct, efficiency, measures_velocity } }, ms,
 * reused, message }`.
 */
function pending(report) {
  return { report, status: 'computing', columns: null, ms: null, reused: false, message: null };
}

export class BoundSlot {
  /** `changed()` is called whenever `state.bound` changes (to redraw Table II). */
  constructor(state, changed) {
    this.state = state;
    this.changed = changed;
    this.worker = null;
    this.busy = false;
    this.id = 0;
  }

  spawn() {
    try {
      this.worker = new Worker(new URL('./bound-worker.js', import.meta.url), { type: 'module' });
    } catch {
      this.worker = null;
      return;
    }
    this.worker.onmessage = ({ data }) => this.reply(data);
    this.worker.onerror = (e) => {
      this.busy = false;
      const b = this.state.bound;
      if (b?.status === 'computing') {
        this.state.bound = { ...b, status: 'failed', message: e.message || 'the bound worker failed' };
        this.changed();
      }
      this.worker.terminate();
      this.worker = null;
    };
  }

  /** Forgets the bound on display; a bound in progress is abandoned at once. */
  cancel() {
    this.id++;
    if (this.busy) {
      this.worker?.terminate();
      this.worker = null;
      this.busy = false;
    }
    document.body.dataset.bound = 'none';
    if (this.state.bound) {
      this.state.bound = null;
      this.changed();
    }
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
    this.busy = false;
    const b = this.state.bound;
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
