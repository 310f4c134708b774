// Web Worker: the Cramér–Rao bound of a run (the core's CramerRao: 18 extra flights of the
// drone), off the main thread. It keeps the last bound and reuses it for a run it covers
// (the same drone: only the seed or a case's settings changed), so that only Table II's
// efficiency column is recomputed then.
//   { id, scenario, report }  →  { id, columns, ms, reused } | { id, error, field }
import { load, CramerRao, coreError } from './core.js';

const ready = load();
let held = null;

self.onmessage = async ({ data }) => {
  await ready;
  const { id, scenario, report } = data;
  try {
    const t0 = performance.now();
    const reused = !!held && held.covers(scenario);
    if (!reused) {
      held?.free();
      held = null;
      held = new CramerRao(scenario);
    }
    const columns = held.columns(report);
    self.postMessage({ id, columns, ms: performance.now() - t0, reused });
  } catch (e) {
    // After a trap the held bound may be unusable: drop it without calling into it.
    if (e instanceof WebAssembly.RuntimeError) held = null;
    const err = coreError(e);
    self.postMessage({ id, error: err.message, field: err.field });
  }
};
