// Web Worker: the Cramér–Rao bound of a run (the core's CramerRao: 18 extra flights of the
// drone), off the main thread, in chunks of steps with a yield between chunks, so that a
// newer request or a cancel stops it within a chunk (≈ 25 ms) without terminating the
// worker, and progress is posted. It keeps the last bound and reuses it for a run it covers
// (the same drone: only the seed or a case's settings changed), so that only Table II's
// efficiency column is recomputed then.
//   { type: 'init', module }          the page's compiled core (no second compilation)
//   { type: 'cancel', id }            stop request `id` (no reply)
//   { id, scenario, report }      →   { id, progress } now and then, then
//                                     { id, columns, ms, reused } | { id, error, field }
import { load, CramerRao, coreError } from './core.js';
import { yieldToEventLoop, serveRequests } from './util.js';

/** Steps of the 18 drones per call (≈ 25 ms), and the period of progress messages (ms). */
const CHUNK = 1000;
const PROGRESS_MS = 100;

let held = null;

serveRequests(load, async ({ id, scenario, report }, live) => {
  let cr = null;
  try {
    const t0 = performance.now();
    const reused = !!held && held.covers(scenario);
    if (!reused) {
      cr = new CramerRao(scenario);
      let last = t0;
      while (!cr.step(CHUNK)) {
        const now = performance.now();
        if (now - last > PROGRESS_MS) {
          last = now;
          self.postMessage({ id, progress: cr.progress() });
        }
        // Lets this worker handle its messages (a cancel, a newer request) between chunks.
        await yieldToEventLoop();
        if (!live()) {
          cr.free();
          return;
        }
      }
      held?.free();
      held = cr;
      cr = null;
    }
    const columns = held.columns(report);
    if (live()) self.postMessage({ id, columns, ms: performance.now() - t0, reused });
  } catch (e) {
    // After a trap the core may be unusable here: drop what it holds without calling into it.
    if (e instanceof WebAssembly.RuntimeError) {
      held = null;
      cr = null;
    }
    cr?.free();
    const err = coreError(e);
    if (live()) self.postMessage({ id, error: err.message, field: err.field });
  }
});
