// Web Worker: holds the Playground of one group of cases and runs it to the horizon on
// request, posting back only the series that changed (arrays transferred, not copied).
// With `Playground.update` the core re-runs only the cases whose settings changed, from the
// recorded drone; with an older core the page says which cases to run (`only`) and a fresh
// Playground runs just those (the drone and the noise do not depend on which cases run, so
// the page's merged result is the full run's, bit for bit).
//   { type: 'init', module }                 load the shared compiled module
//   { type: 'run', id, scenario, only }     → { id, progress, time }… then
//                                              { id, rerun: { drone, cases }, history, top, reports, steps, ms }
//   { type: 'clear' }                        drop the Playground
import * as core from './core.js';
import { scenarioWith, enabledCases } from './state.js';

let ready = null;
let pg = null;

/** Steps per call while running to the horizon, and the period of progress messages (ms). */
const CHUNK = 2000;
const PROGRESS_MS = 50;

/** Runs `pg` to the horizon, posting `{ id, progress, time }` now and then. */
function finish(id) {
  let last = performance.now();
  while (!pg.done()) {
    pg.step(CHUNK);
    const now = performance.now();
    if (now - last > PROGRESS_MS) {
      last = now;
      self.postMessage({ id, progress: pg.progress(), time: pg.time() });
    }
  }
}

function runLegacy(id, scenario, only) {
  pg?.free();
  pg = null;
  const cases = only ?? enabledCases(scenario, core.caseInfo());
  if (!cases.length) return { drone: false, cases: [] };
  pg = new core.Playground(only ? scenarioWith(scenario, core.caseInfo(), only) : scenario);
  finish(id);
  return { drone: !only, cases };
}

function run(id, scenario, only) {
  if (!core.hasUpdate) return runLegacy(id, scenario, only);
  if (!pg) {
    pg = new core.Playground(scenario);
    finish(id);
    return { drone: true, cases: Array.from(pg.caseNumbers()) };
  }
  const r = pg.update(scenario);
  finish(id);
  return r.drone ? { drone: true, cases: Array.from(pg.caseNumbers()) } : { drone: false, cases: Array.from(r.cases) };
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
    const rerun = run(data.id, data.scenario, data.only);
    const ms = performance.now() - t0;
    if (!pg) {
      self.postMessage({ id: data.id, rerun, history: { cases: {} }, top: null, reports: {}, steps: 0, ms });
      return;
    }
    const infos = core.enabledInfos(pg);
    const history = core.readHistory(pg, infos, { only: rerun.cases, drone: rerun.drone });
    const { cases, ...top } = pg.report();
    const reports = Object.fromEntries(cases.filter((c) => rerun.cases.includes(c.case)).map((c) => [c.case, c]));
    self.postMessage({ id: data.id, rerun, history, top, reports, steps: pg.stepsTaken(), ms }, core.buffersOf(history));
  } catch (e) {
    self.postMessage({ id: data.id, error: core.coreError(e).message });
  }
};
