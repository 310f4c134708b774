// Test only: the end-to-end test's window into the page (tests/js/page.test.mjs). The page
// never imports this file, and a shipped site leaves it out; the test loads it into each page
// it opens. It adds to `globalThis.cloeTest` (made by the test's init script, which also
// collects the Content-Security-Policy violations from the page's first moment as
// `cloeTest.cspViolations`) readers of the state that main.js registered (state.js
// `registerPageState`).
import { pageState, digestStore } from './state.js';

const hook = (globalThis.cloeTest ??= { cspViolations: [] });
Object.assign(hook, {
  /** A hash of every number on display (the store's exact bits). */
  digest: () => digestStore(pageState().store),
  /** The forecast-error chart's data, as plain arrays. */
  forecastPlot: () => pageState().plots?.forecast.u.data.map((a) => Array.from(a)),
  /** The labels of the forecast ghost curves on the 3-D path as last drawn. */
  ghosts: () => pageState().ghosts.slice(),
});
