// Web Worker: runs one scenario (usually a subset of the cases) to the horizon and posts the
// decimated history and the report back, with the arrays transferred, not copied. The page
// splits the enabled cases over two such workers so that a re-run uses both cores; the drone
// and the noise do not depend on which cases run, so the merged result is the full run's.
import init, { Playground } from './pkg/cloe_drone.js';

let ready = null;

self.onmessage = async ({ data }) => {
  if (data.type === 'init') {
    ready = init({ module_or_path: data.module });
    return;
  }
  try {
    await ready;
    const t0 = performance.now();
    const pg = new Playground(data.scenario);
    pg.runToEnd();
    const ms = performance.now() - t0;
    const cases = Array.from(pg.caseNumbers());
    const out = {
      t: pg.t(0),
      q: [0, 1, 2, 3, 4, 5].map((i) => pg.trueState(i, 0)),
      y: [0, 1, 2, 3, 4, 5].map((i) => pg.measured(i, 0)),
      w: cases.map((_, c) => [0, 1, 2, 3, 4, 5].map((i) => pg.output(c, i, 0))),
      th: cases.map((_, c) => Array.from({ length: 9 }, (_, k) => pg.thetaHat(c, k, 0))),
      lyap: cases.map((_, c) => pg.lyapunov(c, 0)),
      theory: cases.map((n, c) => (n === 1 ? [pg.theory(c, 1, 0), pg.theory(c, 2, 0)] : [new Float64Array(0), new Float64Array(0)])),
      report: pg.report(),
      cases,
      steps: pg.stepsTaken(),
      ms,
    };
    pg.free();
    const buffers = [out.t, ...out.q, ...out.y, ...out.w.flat(), ...out.th.flat(), ...out.lyap, ...out.theory.flat()].map((a) => a.buffer);
    self.postMessage({ id: data.id, out }, buffers);
  } catch (e) {
    self.postMessage({ id: data.id, error: String(e?.message ?? e) });
  }
};
