// Web Worker: runs one scenario over several seeds off the main thread (the page stays
// responsive) with the core's SweepRunner, and posts each seed's report and the core's
// statistics so far (`cloe sweep`'s) as each seed finishes.
import { load, SweepRunner, coreError } from './core.js';

const ready = load();

self.onmessage = async ({ data }) => {
  await ready;
  const { scenario, seeds } = data;
  let runner;
  try {
    runner = new SweepRunner(scenario);
    for (let i = 0; i < seeds.length; i++) {
      const report = runner.run(seeds[i]);
      self.postMessage({ type: 'seed', seed: seeds[i], index: i, total: seeds.length, report, stats: runner.stats() });
    }
  } catch (e) {
    self.postMessage({ type: 'error', message: coreError(e).message });
    return;
  } finally {
    runner?.free();
  }
  self.postMessage({ type: 'done' });
};
