// Web Worker: holds the Playground of one group of cases and brings it to the horizon on
// request, posting back only the series that changed (arrays transferred, not copied).
// `Playground.update` re-runs only the cases whose settings changed, against the recorded
// drone (or everything from t = 0 if the drone changed); the result is bit for bit a fresh
// run's, and the drone and the noise do not depend on which cases run, so the page's merge of
// the workers' parts is the full run's.
//   { type: 'init', module }           load the shared compiled module
//   { type: 'run', id, scenario, parts?, preview? } → { id, progress, time } now and then
//                                      (with `preview`: a run from t = 0 also sends, every
//                                      PREVIEW_MS, { id, progress, time, preview } with the
//                                      history recorded since the last one), then
//                                      { id, rerun: { drone, cases }, history, top, reports, steps, ms, memory }
//                                      (`memory`: bytes of this worker's WebAssembly memory)
//                                      (`parts`: the series to send, core.js `readHistory`; all without)
//   { type: 'clear' }                  drop the Playground
import * as core from './core.js';

/**
 * Steps per call while running to the horizon, the period of progress messages and that of
 * previews (ms): a preview costs the page a redraw, so a run shorter than PREVIEW_MS sends
 * none.
 */
const CHUNK = 2000;
const PROGRESS_MS = 50;
const PREVIEW_MS = 1000;

let ready = null;
let pg = null;

/**
 * Runs `pg` to the horizon, posting `{ id, progress, time }` now and then and, with
 * `preview` (`{ parts }`, from t = 0), the history recorded since the last preview.
 */
function finish(id, preview) {
  let last = performance.now();
  let shown = last;
  let sent = 0;
  while (!pg.done()) {
    pg.step(CHUNK);
    const now = performance.now();
    if (preview && now - shown > PREVIEW_MS) {
      shown = now;
      last = now;
      const infos = core.enabledInfos(pg);
      const h = core.readHistory(pg, infos, { from: sent, parts: preview.parts, forecasts: false });
      sent = pg.historyLength();
      self.postMessage({ id, progress: pg.progress(), time: pg.time(), preview: h }, core.buffersOf(h));
    } else if (now - last > PROGRESS_MS) {
      last = now;
      self.postMessage({ id, progress: pg.progress(), time: pg.time() });
    }
  }
}

/**
 * Brings `pg` to `scenario` at the horizon (previews of a run from t = 0 with `preview`);
 * returns what re-ran: `{ drone, cases }`.
 */
function run(id, scenario, preview) {
  let rerun;
  if (pg) {
    rerun = pg.update(scenario);
  } else {
    pg = new core.Playground(scenario);
    rerun = { drone: true };
  }
  finish(id, rerun.drone ? preview : null);
  return rerun.drone ? { drone: true, cases: Array.from(pg.caseNumbers()) } : { drone: false, cases: Array.from(rerun.cases) };
}

self.onmessage = async ({ data }) => {
  if (data.type === 'init') {
    ready = core.load(data.module);
    return;
  }
  if (data.type === 'clear') {
    pg?.free();
    pg = null;
    return;
  }
  try {
    await ready;
    const t0 = performance.now();
    const rerun = run(data.id, data.scenario, data.preview ? { parts: data.parts ?? null } : null);
    const ms = performance.now() - t0;
    const infos = core.enabledInfos(pg);
    const history = core.readHistory(pg, infos, { only: rerun.cases, drone: rerun.drone, parts: data.parts ?? null });
    const { cases, ...top } = core.reportOf(pg);
    const reports = Object.fromEntries(cases.filter((c) => rerun.cases.includes(c.case)).map((c) => [c.case, c]));
    self.postMessage({ id: data.id, rerun, history, top, reports, steps: pg.stepsTaken(), ms, memory: core.memoryBytes() }, core.buffersOf(history));
  } catch (e) {
    const trap = e instanceof WebAssembly.RuntimeError;
    // After a trap the Playground may hold a borrow: drop it without calling into it.
    if (!trap) pg?.free();
    pg = null;
    self.postMessage({ id: data.id, error: `${trap ? 'RuntimeError: ' : ''}${core.coreError(e).message}`, trap });
  }
};
