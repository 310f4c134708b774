// The "Refine" step under the tables: the batch refine of the run on display (the core's
// Refiner in refine-worker.js: a batch output-error fit over the whole run at full weight for
// each Gauss–Newton case, as `cloe run --refine`), on request, never blocking the page. A new
// run cancels a refine in progress and forgets a finished one; `state.refine` says which
// report it belongs to, so a stale result is never shown. body[data-refine]: none,
// unavailable, computing, done, failed.
import { makeTable, makeCell, thetaNames, THETA_UNITS } from './tables.js';
import { fmt } from './plots.js';
import { spawnWorker } from './util.js';

const $ = (id) => document.getElementById(id);

/** The numbers of the enabled cases of `scenario` whose law is Gauss–Newton (`infos`: caseInfo). */
export function refinableCases(scenario, infos) {
  return infos
    .filter((i) => scenario?.cases?.[i.key]?.enabled && scenario.cases[i.key].law?.gauss_newton)
    .map((i) => i.number);
}

export class RefineSlot {
  /** `changed()` is called whenever `state.refine` changes (after it is drawn), e.g. to refit an embed. */
  constructor(state, changed = () => {}) {
    this.state = state;
    this.changed = changed;
    /** The page's compiled core, shared with the worker (set once loaded). */
    this.module = null;
    this.worker = null;
    this.id = 0;
    this.busy = false;
  }

  /** Wires the button (once the page's elements exist). */
  wire() {
    $('refine-run')?.addEventListener('click', () => this.request());
  }

  spawn() {
    this.worker = spawnWorker(new URL('./refine-worker.js', import.meta.url), this.module, (data) => this.reply(data), (message) => {
      this.worker = null;
      this.busy = false;
      if (this.state.refine?.status === 'computing') this.set({ ...this.state.refine, status: 'failed', message: message || 'the refine worker failed' });
    });
  }

  /** The scenario of the report on display, if it is a finished run's (as the bound's). */
  source() {
    const s = this.state;
    const r = s.report;
    if (!r?.done) return null;
    const scenario = s.lastRun?.report === r ? s.lastRun.scenario : s.source === 'pg' ? s.scenario : null;
    return scenario ? { scenario, report: r } : null;
  }

  /** Forgets a refine of another report (cancelling one in progress) and updates the button. */
  follow() {
    const r = this.state.report;
    if (this.state.refine && this.state.refine.report !== r) this.cancel();
    this.draw();
  }

  cancel() {
    if (this.busy) {
      this.worker?.postMessage({ type: 'cancel', id: this.id });
      this.busy = false;
    }
    this.id++;
    if (this.state.refine) this.set(null);
  }

  /** Refines the finished run on display. */
  request() {
    const src = this.source();
    if (!src) return;
    this.cancel();
    if (!this.worker) this.spawn();
    const base = { report: src.report, results: [], progress: 0, ms: null, message: null };
    if (!this.worker) {
      this.set({ ...base, status: 'unavailable', message: 'this browser cannot start a Web Worker' });
      return;
    }
    this.busy = true;
    const cases = src.report.cases.map((c) => ({ case: c.case, theta_hat: c.theta_hat, diverged: c.diverged }));
    this.worker.postMessage({ id: this.id, scenario: src.scenario, report: { cases } });
    this.set({ ...base, status: 'computing' });
  }

  reply(data) {
    if (data.id !== this.id || !this.state.refine) return;
    const r = this.state.refine;
    if (data.progress !== undefined) {
      this.set({ ...r, progress: data.progress, results: data.results });
      return;
    }
    this.busy = false;
    if (data.error) this.set({ ...r, status: 'failed', message: data.error });
    else this.set({ ...r, status: 'done', progress: 1, results: data.results, ms: data.ms });
  }

  set(refine) {
    this.state.refine = refine;
    this.draw();
    this.changed();
  }

  /** The button, the status line and the refined table, from `state.refine`. */
  draw() {
    const s = this.state;
    const btn = $('refine-run');
    const status = $('refine-status');
    const box = $('refine-table');
    if (!btn || !status || !box) return;
    const src = this.source();
    const cases = src ? refinableCases(src.scenario, s.infos ?? []) : [];
    const r = s.refine;
    btn.disabled = !src || !cases.length || r?.status === 'computing';
    document.body.dataset.refine = r?.status ?? 'none';
    if (!r) {
      box.replaceChildren();
      delete box.dataset.ms;
      status.textContent = !src ? 'Refine is offered once a run reaches its horizon (Run to end).'
        : !cases.length ? 'No case of this scenario runs a Gauss–Newton law (the robust presets do): nothing to refine.'
          : `Refines Cases ${cases.join(', ')} by a batch fit over the whole run at full weight (about twice the run’s time, in a Web Worker).`;
      return;
    }
    if (r.status === 'computing') status.textContent = `Refining in a Web Worker… ${Math.floor(100 * r.progress)} % of the cases`;
    else if (r.status === 'done') status.textContent = `Refined in ${(r.ms / 1000).toFixed(1)} s: Θ̂ of the batch fit, its σ from the fit’s normal matrix, and the smoothed trajectory (the refined model’s) against the truth.`;
    else status.textContent = `No refine: ${r.message}.`;
    if (r.ms !== null) box.dataset.ms = String(r.ms);
    box.replaceChildren(...refinedTables(r.report, r.results, s.labels));
  }
}

/** One block per refined case: θ̂, |Θ̃| % and σ per parameter, then the fit and the trajectories. */
function refinedTables(report, results, labels) {
  if (!labels) return [];
  const THETA = thetaNames(labels);
  return results.map(({ case: n, refined: f }) => {
    const c = report.cases.find((k) => k.case === n);
    const head = ['k', 'true', `Case ${n} θ̂ refined`, '|Θ̃| %', 'σ (fit)'];
    const rows = THETA.map((name, k) => {
      const th = makeCell('th', name);
      th.appendChild(makeCell('small', ` ${THETA_UNITS[k] ?? ''}`, 'unit'));
      const e = f.theta_err_pct[k];
      return [th, makeCell('td', fmt(c.theta_true[k])), makeCell('td', fmt(f.theta_hat[k])),
        makeCell('td', e.toFixed(3), e < 1 ? 'good' : e < 10 ? 'fair' : 'poor'),
        makeCell('td', f.sd[k] == null ? '–' : fmt(f.sd[k]))];
    });
    const shared = f.start_case != null && f.start_case !== n ? `; one fit with Case ${f.start_case} (the same batch problem)` : '';
    const fit = f.note ? `not refined: ${f.note}` : `${f.iterations} trial step${f.iterations === 1 ? '' : 's'}, ${f.converged ? 'converged' : 'not converged'}${shared}`;
    const block = makeTable(`Case ${n} refined: ${fit}`, head, rows);
    if (f.rms_error_vs_truth) {
      const list = (v) => v.map((x) => fmt(x)).join(', ');
      block.appendChild(makeCell('p', `RMS(w − q_true), x y z φ θ ψ: smoothed (refined model) ${list(f.rms_error_vs_truth)}; the run’s model ${list(c.rms_error_vs_truth)}.`, 'help'));
    }
    if (f.diagnostics) {
      block.appendChild(makeCell('p', `Refined model: ${f.diagnostics.adequate ? '● ' : '○ '}${f.diagnostics.summary}.`, f.diagnostics.adequate ? 'help good' : 'help poor'));
    }
    return block;
  });
}
