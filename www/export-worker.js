// Web Worker: runs a scenario to the horizon and writes its CSV (the core's `csv()`, the
// format of `cloe --csv`) off the main thread, so a long run's export does not freeze the
// page. { scenario } → { progress } now and then, then { csv } or { error }.
import { load, Playground, coreError } from './core.js';

const ready = load();
const CHUNK = 5000;
const PROGRESS_MS = 100;

self.onmessage = async ({ data }) => {
  await ready;
  let pg;
  try {
    pg = Playground.unrecorded(data.scenario);
    let last = performance.now();
    while (!pg.done()) {
      pg.step(CHUNK);
      if (performance.now() - last > PROGRESS_MS) {
        last = performance.now();
        self.postMessage({ progress: pg.progress() });
      }
    }
    self.postMessage({ csv: pg.csv() });
  } catch (e) {
    self.postMessage({ error: coreError(e).message });
  } finally {
    pg?.free();
  }
};
