// The run's downloads: the CSV (the core's `csv()`, the format of `cloe --csv`) and the JSON
// (scenario and report). Both need the whole run in a Playground: after a run on the workers
// the CSV is computed in a Web Worker (export-worker.js), so the page stays responsive, with
// its progress on the CSV button. `page` is `{ state, runner, … }` (app.js).
import * as views from './views.js';

const $ = (id) => document.getElementById(id);

/** Saves `text` as the file `name` of MIME type `type`. */
function download(name, type, text) {
  const a = document.createElement('a');
  a.href = URL.createObjectURL(new Blob([text], { type }));
  a.download = name;
  document.body.appendChild(a);
  a.click();
  setTimeout(() => { URL.revokeObjectURL(a.href); a.remove(); }, 0);
}

/**
 * The CSV button: the main-thread Playground's CSV when it holds the run (after Pause or
 * Step a partial file, named and said so), else the whole run's, computed in a worker.
 */
export function downloadCsv(page) {
  const { state } = page;
  const pg = state.pg;
  // A diverged case's columns are empty from its divergence on: said beside the download.
  const stopped = (state.report?.cases ?? []).filter((c) => c.diverged);
  if (stopped.length) views.showMessage(state, `In the CSV, ${stopped.map((c) => `Case ${c.case}'s columns end at t = ${c.divergence.time.toFixed(3)} s, where it diverged`).join('; ')} (empty cells after).`);
  // After Pause or Step the main-thread run is not at the horizon: say the file is partial.
  if (state.source === 'pg' && pg.stepsTaken() > 0 && !pg.done()) {
    views.showMessage(state, `The CSV holds the run up to t = ${pg.time().toFixed(2)} s of ${state.scenario.horizon} s (paused): partial. Run to end first for the whole run.`);
    download(`cloe-run-partial-${pg.time().toFixed(1)}s.csv`, 'text/csv', pg.csv());
    return;
  }
  if (pg.done()) {
    download('cloe-run.csv', 'text/csv', pg.csv());
    return;
  }
  exportCsv(page, state.scenario);
}

/** The JSON button: the scenario and the report of the whole run. */
export function downloadJson(page) {
  const pg = page.runner.finished();
  const report = pg.report();
  // Each case's status in words beside the report (`cloe run --json`'s, unchanged).
  const status = Object.fromEntries(report.cases.map((c) => [`case${c.case}`, c.diverged ? `diverged at t = ${c.divergence.time.toFixed(3)} s and was stopped: ${c.divergence.reason}` : `ran to t = ${report.time.toFixed(3)} s`]));
  download('cloe-run.json', 'application/json', JSON.stringify({ scenario: pg.scenario(), status, report }, null, 2));
}

/**
 * The whole run's CSV, computed in a Web Worker (the page stays responsive), with the
 * progress on the CSV button; on the main thread if workers are unavailable.
 */
function exportCsv(page, scenario) {
  const { state, runner } = page;
  const button = $('btn-csv');
  let worker;
  try {
    worker = new Worker(new URL('./export-worker.js', import.meta.url), { type: 'module' });
  } catch {
    download('cloe-run.csv', 'text/csv', runner.finished().csv());
    return;
  }
  button.disabled = true;
  button.textContent = 'CSV 0 %';
  const done = () => {
    worker.terminate();
    button.disabled = false;
    button.textContent = 'CSV';
  };
  worker.onmessage = ({ data }) => {
    if (data.progress !== undefined) {
      button.textContent = `CSV ${Math.floor(data.progress * 100)} %`;
      return;
    }
    done();
    if (data.error) views.showMessage(state, `The CSV export failed: ${data.error}`);
    else download('cloe-run.csv', 'text/csv', data.csv);
  };
  worker.onerror = (e) => {
    done();
    views.showMessage(state, `The CSV export failed (${e.message}).`);
  };
  worker.postMessage({ scenario });
}
