// Web Worker: the drone family of `cloe family` off the main thread, with the core's
// FamilyRunner, one run (drone, noise seed) at a time, posting the core's statistics after
// each run; the page stops it by terminating the worker.
//   { scenario, drones, familySeed, seeds }
//     → { type: 'start', total, members, seeds }
//     → { type: 'run', done, total, member, seed, ms, stats } after each run
//     → { type: 'done' } | { type: 'error', message, field }
import { load, FamilyRunner, coreError } from './core.js';

const ready = load();

self.onmessage = async ({ data }) => {
  await ready;
  const { scenario, drones, familySeed, seeds } = data;
  let runner;
  try {
    runner = new FamilyRunner(scenario, drones, familySeed, seeds);
    const total = runner.total();
    self.postMessage({ type: 'start', total, members: runner.members(), seeds: Array.from(runner.seeds()) });
    for (;;) {
      const t0 = performance.now();
      const run = runner.runNext();
      if (run === null) break;
      self.postMessage({ type: 'run', done: runner.runsDone(), total, ...run, ms: performance.now() - t0, stats: runner.stats() });
    }
  } catch (e) {
    const err = coreError(e);
    self.postMessage({ type: 'error', message: err.message, field: err.field });
    return;
  } finally {
    runner?.free();
  }
  self.postMessage({ type: 'done' });
};
