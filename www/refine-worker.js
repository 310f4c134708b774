// Web Worker: the batch refine of a finished run (the core's Refiner: the drone flown again,
// then each Gauss–Newton case's final Θ̂ refined by a batch output-error fit over the whole
// run), off the main thread, a case at a time with a yield between cases, so that a newer
// request or a cancel stops it after the case in progress and progress is posted.
//   { type: 'init', module }          the page's compiled core (no second compilation)
//   { type: 'cancel', id }            stop request `id` (no reply)
//   { id, scenario, report }      →   { id, progress, results } after each case, then
//                                     { id, results, ms } | { id, error, field }
import { load, Refiner, coreError } from './core.js';
import { yieldToEventLoop, serveRequests } from './util.js';

serveRequests(load, async ({ id, scenario, report }, live) => {
  let rf = null;
  try {
    const t0 = performance.now();
    rf = new Refiner(scenario, report);
    while (!rf.step()) {
      self.postMessage({ id, progress: rf.progress(), results: rf.results() });
      // Lets this worker handle its messages (a cancel, a newer request) between cases.
      await yieldToEventLoop();
      if (!live()) {
        rf.free();
        return;
      }
    }
    const results = rf.results();
    rf.free();
    rf = null;
    if (live()) self.postMessage({ id, results, ms: performance.now() - t0 });
  } catch (e) {
    // After a trap the core may be unusable here: drop what it holds without calling into it.
    if (!(e instanceof WebAssembly.RuntimeError)) rf?.free();
    const err = coreError(e);
    if (live()) self.postMessage({ id, error: err.message, field: err.field });
  }
});
