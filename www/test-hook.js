// Test only: the end-to-end test's window into the page (tests/js/page.test.mjs). The page
// never imports this file, and a shipped site leaves it out; the test loads it into each page
// it opens. It adds to `globalThis.cloeTest` (made by the test's init script, which also
// collects the Content-Security-Policy violations from the page's first moment as
// `cloeTest.cspViolations`) readers of the state that app.js registered (state.js
// `registerPageState`).
import { pageState, digestStore } from './state.js';
import { memoryBytes } from './core.js';

const hook = (globalThis.cloeTest ??= { cspViolations: [] });
Object.assign(hook, {
  /** A hash of every number on display (the store's exact bits). */
  digest: () => digestStore(pageState().store),
  /**
   * The WebAssembly memories of the page (bytes): this thread's, then each run worker's at
   * its last reply, and their sum, `{ parts, total }`.
   */
  memory: () => {
    const parts = [memoryBytes(), ...pageState().workerMemory];
    return { parts, total: parts.reduce((a, b) => a + b, 0) };
  },
  /** The refine on display (refine.js `state.refine`): its status and results, as plain data. */
  refine: () => {
    const r = pageState().refine;
    return r ? { status: r.status, results: r.results, message: r.message } : null;
  },
  /** Samples of the history on display (it grows while a worker run from t = 0 advances). */
  samples: () => pageState().store?.n ?? 0,
  /** The forecast-error chart's data, as plain arrays. */
  forecastPlot: () => pageState().plots?.forecast.u.data.map((a) => Array.from(a)),
  /** The labels of the forecast ghost curves on the 3-D path as last drawn. */
  ghosts: () => pageState().ghosts.slice(),
  /** The charts on display whose y axis is narrower than its longest tick label (clipped ticks). */
  clippedTicks: () => {
    const p = pageState().plots;
    if (!p) return [];
    const charts = [...p.states, ...p.theta, ...p.errors, ...(p.forecast ? [p.forecast] : [])].filter((c) => c.wrap.offsetParent !== null);
    return charts.flatMap(({ u }) => {
      const axis = u.axes[1];
      const ctx = document.createElement('canvas').getContext('2d');
      ctx.font = axis.font[0];
      const widest = Math.max(0, ...(axis._values ?? []).map((v) => ctx.measureText(String(v)).width / (window.devicePixelRatio || 1)));
      return widest + axis.ticks.size > axis._size ? [`ticks of “${u.root.querySelector('.u-title')?.textContent}” ${widest.toFixed(0)} px + ticks in a ${axis._size} px axis`] : [];
    });
  },
});
