// Web Worker: the drone family of `cloe family` off the main thread, with the core's
// FamilyRunner, one piece of work at a time: a run (drone, noise seed), or with `crlb` a chunk
// of a drone's Cramér–Rao bound (its 18 perturbed flights, before its runs, as `cloe family
// --crlb`); it posts the core's statistics after each run and the bound's progress now and
// then. The page stops it by terminating the worker (a chunk lasts ≈ 25 ms).
//   { scenario, drones, familySeed, seeds, crlb }
//     → { type: 'start', total, bounds, members, seeds }
//     → { type: 'bound', member, progress, boundsDone, bounds, done, ms } (done, or ≥ 100 ms apart)
//     → { type: 'run', done, total, member, seed, ms, stats } after each run
//     → { type: 'done' } | { type: 'error', message, field }
import { load, FamilyRunner, coreError } from './core.js';

/** Integration steps of a bound's 18 drones per call (≈ 25 ms), and the period of its progress messages (ms). */
const CHUNK = 1000;
const PROGRESS_MS = 100;

const ready = load();

self.onmessage = async ({ data }) => {
  await ready;
  const { scenario, drones, familySeed, seeds, crlb, reality } = data;
  let runner;
  try {
    runner = new FamilyRunner(scenario, drones, familySeed, seeds, crlb, reality);
    const total = runner.total();
    const bounds = runner.boundsTotal();
    self.postMessage({ type: 'start', total, bounds, members: runner.members(), seeds: Array.from(runner.seeds()) });
    let boundMs = 0;
    let posted = performance.now();
    for (;;) {
      const t0 = performance.now();
      const work = runner.step(CHUNK);
      if (work === null) break;
      const ms = performance.now() - t0;
      if (work.kind === 'bound') {
        boundMs += ms;
        if (work.done || t0 + ms - posted > PROGRESS_MS) {
          posted = t0 + ms;
          self.postMessage({ type: 'bound', member: work.member, progress: work.progress, done: work.done, boundsDone: runner.boundsDone(), bounds, ms: boundMs });
          if (work.done) boundMs = 0;
        }
      } else {
        self.postMessage({ type: 'run', done: runner.runsDone(), total, member: work.member, seed: work.seed, ms, stats: runner.stats() });
      }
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
