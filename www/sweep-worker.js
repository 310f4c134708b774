// Web Worker: runs one scenario over several seeds off the main thread (the page stays
// responsive) and posts each seed's report as it finishes.
import { load, Playground, coreError } from './core.js';

const ready = load();

self.onmessage = async ({ data }) => {
  await ready;
  const { scenario, seeds } = data;
  for (let i = 0; i < seeds.length; i++) {
    let report;
    try {
      const pg = new Playground({ ...scenario, seed: seeds[i] });
      pg.runToEnd();
      report = pg.report();
      pg.free();
    } catch (e) {
      self.postMessage({ type: 'error', message: coreError(e).message });
      return;
    }
    self.postMessage({ type: 'seed', seed: seeds[i], index: i, total: seeds.length, report });
  }
  self.postMessage({ type: 'done' });
};
