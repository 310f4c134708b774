// The page's state, declared in one place, and small pure helpers on it (no DOM, no wasm:
// importable in Node for the unit tests).

/**
 * The one state object of the page. Every field is declared here; other modules assign
 * fields, never add them (the object is sealed: adding one throws).
 */
export function createState() {
  return Object.seal({
    /** The current valid scenario (normalized by the core). */
    scenario: null,
    /** The last scenario that ran to the horizon (where a trap of the core goes back to). */
    lastGood: null,
    /**
     * The last run to the horizon, `{ report, scenario }`: the report and the scenario it is
     * of (a worker run's report may be of an earlier scenario than `scenario` after a Stop),
     * for Table II's bound (bound.js `follow`).
     */
    lastRun: null,
    /**
     * Traps of the core since the last run that reached its horizon (recover.js): from the
     * third on the page goes back to the paper's preset rather than `lastGood`; after the
     * fifth it stops trying.
     */
    traps: 0,
    /** Whether it is the paper's scenario (the paper's values shown in brackets). */
    isPaper: false,
    /** `caseInfo()` of every registered case, and `labels()`, from the core. */
    infos: [],
    labels: null,
    /** The preset buttons (`presetButtons`) with each preset's JSON. */
    presets: [],
    /** The paper's Θ and tables (`paperTables()`). */
    paper: null,
    /** Numbers of the enabled cases, in the core's order; Θ of the drone. */
    cases: [],
    theta: [],
    /** The history on display (see `emptyStore`) and the report it belongs to. */
    store: null,
    /** An embed's finished run, whole, of which `store` shows the part up to the playhead (playback.js). */
    full: null,
    report: null,
    /** Where the display comes from: 'pg' (the main-thread Playground) or 'workers'. */
    source: 'pg',
    /** The main-thread Playground (play, step, exports; and runs with `?workers=0`). */
    pg: null,
    /** Playing in real time. */
    playing: false,
    /** View options from the URL. */
    view: { embed: false, plots: [], hidden: [] },
    /**
     * Messages: from the URL, the JSON editor's rejected Apply, the run (divergence, trap),
     * and one per control holding a value not applied (`fields`: data-path → message).
     */
    messages: { url: [], config: null, run: [], fields: {}, core: null },
    /** Why the plots do not show the controls' scenario (null: they do), for the "stale" marker. */
    stale: null,
    /** Bytes of each run worker's WebAssembly memory at its last reply (runner.js). */
    workerMemory: [],
    /** The last run's timing, for #timing: { wall, compute, draw, mode, steps, rerun }. */
    timing: null,
    /**
     * Table II's Cramér–Rao bound (bound.js): `{ report, status, columns, ms, reused,
     * message }` for the report it belongs to, or null.
     */
    bound: null,
    /** The batch refine of the run on display (refine.js): `{ report, status, progress, results, ms, message }`, or null. */
    refine: null,
    /** The chart objects (built by views.js). */
    plots: null,
    path: null,
    /** The forecast ghost curves on the 3-D path as last drawn (their labels). */
    ghosts: [],
    /** The number in the next control's element id (`c0`, `c1`, …; controls.js): ids stay unique across re-renders. */
    nextControlId: 0,
    /** The seed sweep's Web Worker while a sweep runs (sweep.js), else null. */
    sweepWorker: null,
    /** The drone family's Web Worker while a family runs (family.js), else null. */
    familyWorker: null,
  });
}

let registered = null;

/**
 * Makes `state` the page's state for code outside the page's modules that reads it: the
 * end-to-end test's hook (test-hook.js, never loaded by the page). app.js calls it once.
 * @param {object} state from `createState()`
 */
export function registerPageState(state) {
  registered = state;
}

/** The state given to `registerPageState` (null before). */
export function pageState() {
  return registered;
}

// ------------------------------------------------------------- store

/**
 * An empty history for the enabled cases `numbers`:
 * `{ n, t, q: [6], y: [6], thetaTrue: [9], w: [case][6], thetaHat: [case][9], theory: [case]{ name: [] }, forecastPaths: [case] }`:
 * the time `t`, the drone's true state `q` and its measurements `y`, the true Θ(t)
 * `thetaTrue` (empty when constant), each case's model output `w` and estimate Θ̂(t)
 * `thetaHat`, its theory series (Lyapunov function, ‖E‖, μ1: `caseInfo().theory`) and its
 * forecast paths (see `forecastAt`, or null),
 * indexed by the case's position in `numbers`.
 * @param {object[]} infos caseInfo of the enabled cases, in order
 */
export function emptyStore(infos) {
  const list = (k) => Array.from({ length: k }, () => []);
  return {
    n: 0,
    t: [],
    q: list(6),
    y: list(6),
    thetaTrue: list(9),
    w: infos.map(() => list(6)),
    thetaHat: infos.map(() => list(9)),
    theory: infos.map((i) => Object.fromEntries(i.theory.map((name) => [name, []]))),
    forecastPaths: infos.map(() => null),
  };
}

/**
 * From a case's forecast paths (`[n, m, t_0…t_{n−1}, x, y, z, …]`, the core's
 * `forecastPaths`): the latest path issued at or before `time` (s), as `{ t, xs, ys, zs }`,
 * or null (none yet, or no forecasts).
 * @param {ArrayLike<number> | null} paths
 * @param {number} time
 */
export function forecastAt(paths, time) {
  if (!paths || paths.length < 2 || !(paths[0] > 0)) return null;
  const n = paths[0];
  const m = paths[1];
  let i = -1;
  // Issue times increase: the last one ≤ time (a hair of rounding allowed).
  for (let j = 0; j < n; j++) if (paths[2 + j] <= time + 1e-9) i = j; else break;
  if (i < 0) return null;
  const base = 2 + n + 3 * m * i;
  const xs = new Array(m);
  const ys = new Array(m);
  const zs = new Array(m);
  for (let j = 0; j < m; j++) {
    xs[j] = paths[base + 3 * j];
    ys[j] = paths[base + 3 * j + 1];
    zs[j] = paths[base + 3 * j + 2];
  }
  return { t: paths[2 + i], xs, ys, zs };
}

function append(dst, src) {
  for (let i = 0; i < src.length; i++) dst.push(src[i]);
}

/**
 * Appends a `readHistory` chunk (from `store.n` on for the drone, from each case's own
 * length for the cases) to `store`, in place.
 */
export function appendHistory(store, infos, h) {
  append(store.t, h.t);
  for (let i = 0; i < 6; i++) {
    append(store.q[i], h.q[i]);
    append(store.y[i], h.y[i]);
  }
  if (h.thetaTrue) for (let k = 0; k < 9; k++) append(store.thetaTrue[k], h.thetaTrue[k]);
  infos.forEach((info, c) => {
    const d = h.cases[info.number];
    if (!d) return;
    for (let i = 0; i < 6; i++) append(store.w[c][i], d.w[i]);
    for (let k = 0; k < 9; k++) append(store.thetaHat[c][k], d.thetaHat[k]);
    for (const name of info.theory) append(store.theory[c][name], d.theory[name]);
    if (d.forecastPaths) store.forecastPaths[c] = d.forecastPaths;
  });
  store.n = store.t.length;
}

/** `arr` cut or padded with null to length `n` (uPlot wants every series as long as t). */
export function padded(arr, n) {
  if (arr.length === n) return arr;
  const out = Array.prototype.slice.call(arr, 0, n);
  while (out.length < n) out.push(null);
  return out;
}

/**
 * A hash of every number in the store (their exact bits), for comparing two runs.
 * @returns {string} 16 hex digits
 */
export function digestStore(store) {
  let h1 = 0x811c9dc5;
  let h2 = 0x01000193;
  const f = new Float64Array(1);
  const u = new Uint32Array(f.buffer);
  const eat = (a) => {
    h1 = Math.imul(h1 ^ a.length, 16777619) >>> 0;
    for (let i = 0; i < a.length; i++) {
      f[0] = a[i];
      h1 = Math.imul(h1 ^ u[0], 16777619) >>> 0;
      h2 = Math.imul(h2 ^ u[1], 2246822519) >>> 0;
      h2 = (h2 ^ h1) >>> 0;
    }
  };
  eat(store.t);
  store.q.forEach(eat);
  store.y.forEach(eat);
  // The true Θ(t) only when it changes (an empty series would change every digest).
  (store.thetaTrue ?? []).forEach((a) => a.length && eat(a));
  store.w.forEach((c) => c.forEach(eat));
  store.thetaHat.forEach((c) => c.forEach(eat));
  store.theory.forEach((c) => Object.keys(c).sort().forEach((k) => eat(c[k])));
  // The forecast paths only when there are (a run without forecasts keeps its digest).
  (store.forecastPaths ?? []).forEach((a) => a?.[0] > 0 && eat(a));
  return h1.toString(16).padStart(8, '0') + h2.toString(16).padStart(8, '0');
}

// ------------------------------------------------------------- cases

/**
 * Okabe–Ito hues (colour-blind safe) for the cases, by position in caseInfo; black is left
 * out (the truth is drawn near-black). Reddish purple, orange, sky blue and yellow are
 * darkened so that every colour stands at least 3:1 against the white panel and against
 * the dark theme's (#0d1117, #161b22).
 */
export const CASE_PALETTE = ['#0072B2', '#D55E00', '#009E73', '#B35C94', '#AD6A00', '#1F8FD1', '#8F8600'];

/** A dash pattern per case position besides its colour (solid, long dash, dots, dash-dot, …). */
export const CASE_DASHES = [[], [10, 4], [2, 3], [10, 3, 2, 3], [6, 2], [2, 6], [14, 3, 2, 3, 2, 3]];

/** Display properties of each case, built from caseInfo: `{ [number]: { name, label, color } }`. */
export function caseStyles(infos) {
  return Object.fromEntries(infos.map((info, i) => [info.number, {
    name: `Case ${info.number} ${info.name}`,
    label: info.label,
    color: CASE_PALETTE[i % CASE_PALETTE.length],
  }]));
}

/** The dash pattern of each case, by its position in caseInfo: `{ [number]: number[] }`. */
export function caseDashes(infos) {
  return Object.fromEntries(infos.map((info, i) => [info.number, CASE_DASHES[i % CASE_DASHES.length]]));
}

/**
 * The wall time of running the workers' loads `loads` (cost units, one per worker) on `cores`
 * cores shared fairly (each of m running workers gets min(1, cores/m) of a core): a worker
 * that finishes hands its share to the others. With no more workers than cores it is the
 * largest load; with more, at least total/cores and at least the largest.
 * @param {number[]} loads
 * @param {number} cores
 */
export function makespan(loads, cores) {
  const left = loads.filter((l) => l > 0).sort((a, b) => a - b);
  let t = 0;
  let done = 0;
  for (let i = 0; i < left.length; i++) {
    const speed = Math.min(1, cores / (left.length - i));
    t += (left[i] - done) / speed;
    done = left[i];
  }
  return t;
}

/** Most workers a split may use: each holds its own drone, history and tape (memory). */
export const MAX_WORKERS = 4;

/**
 * Splits the case numbers `numbers` over up to `maxWorkers` workers on `cores` cores so that
 * the run ends soonest (`makespan`): each worker that gets a case pays `droneCost` (its own
 * drone) plus the cost of its cases (`costs[n]`, else caseInfo's `cost`). More workers than
 * cores pay when the cases are few and heavy (three Gauss–Newton cases on two cores: 1.5
 * case loads instead of 2). Exact (every assignment) and deterministic: ties go to fewer
 * workers (less memory), then to the smaller spread between the busiest and the idlest,
 * then to the first assignment found with case `numbers[0]` on the first worker. Returns the
 * non-empty groups, each in the order of `numbers`.
 * @param {number[]} numbers enabled cases in caseInfo order
 * @param {object[]} infos caseInfo (for `cost`)
 * @param {number} droneCost
 * @param {{ cores?: number, maxWorkers?: number, costs?: Object<number, number> }} [opts]
 * @returns {number[][]}
 */
export function splitCases(numbers, infos, droneCost, { cores = 2, maxWorkers = 2, costs = {} } = {}) {
  const cost = numbers.map((n) => costs[n] ?? infos.find((i) => i.number === n)?.cost ?? 1);
  const n = numbers.length;
  if (n < 2 || maxWorkers < 2) return n ? [numbers.slice()] : [];
  const k = Math.min(maxWorkers, n);
  let best = null;
  // Case 0 stays on worker 0; the others' workers are the digits of `code` in base k.
  for (let code = 0; code < k ** (n - 1); code++) {
    const load = new Array(k).fill(0);
    load[0] = droneCost + cost[0];
    for (let j = 1, c = code; j < n; j++, c = Math.floor(c / k)) {
      const w = c % k;
      if (load[w] === 0) load[w] = droneCost;
      load[w] += cost[j];
    }
    // Workers numbered in order of use only (a gap is the same split as without it).
    const gap = load.indexOf(0);
    if (gap >= 0 && load.slice(gap).some((l) => l > 0)) continue;
    const used = load.filter((l) => l > 0);
    const time = makespan(used, cores);
    const spread = Math.max(...used) - Math.min(...used);
    const better = !best || time < best.time
      || (time === best.time && (used.length < best.workers || (used.length === best.workers && spread < best.spread)));
    if (better) best = { time, workers: used.length, spread, code };
  }
  const groups = Array.from({ length: best.workers }, () => []);
  groups[0].push(numbers[0]);
  for (let j = 1, c = best.code; j < n; j++, c = Math.floor(c / k)) groups[c % k].push(numbers[j]);
  // In the order of their first cases.
  return groups.sort((a, b) => numbers.indexOf(a[0]) - numbers.indexOf(b[0]));
}

/**
 * The run time model of `expectedSeconds`, fitted to the 14 presets' runs on this project's
 * 2-core machine, idle (headless Chromium, two workers, 2026-12-21; measured 0.68–5.85 s, the
 * model within 12 % of each), its Gauss–Newton and Kalman factors refitted to the `paper`,
 * `robust` and `compare-robust` runs of `scripts/bench-page.mjs` on the same machine after the
 * reverse pass through the roll and pitch laws (2026-12-24: 0.86, 2.45, 4.42 s; the model
 * 0.88, 2.42, 4.49 s; with more workers than cores it takes the split's `makespan`): seconds
 * per step and cost unit (caseInfo's `cost`, an
 * instruction count, and the drone's `droneCost`) of the busier worker; the factor on a
 * case's cost with the Gauss–Newton law and, per case key, where WebAssembly runs a case
 * slower than its instruction count says (the Kalman filters' matrix work); a fixed part
 * (starting the run, drawing it). A busier machine takes longer: two to three times as long
 * with two other jobs running.
 */
export const RUN_TIME = { perUnitStep: 0.23e-9, gaussNewton: 6.5, byKey: { kalman_full: 4.5, kalman_position: 4.5 }, fixed: 0.4 };

/**
 * The cost of a step of each enabled case of `scenario` as `RUN_TIME` weighs it (caseInfo's
 * `cost` times the factors of its law and its key): `{ [number]: cost }`.
 * @param {object} scenario a normalized scenario
 * @param {object[]} infos caseInfo
 */
export function caseCosts(scenario, infos) {
  const on = infos.filter((i) => scenario.cases?.[i.key]?.enabled);
  return Object.fromEntries(on.map((i) => [i.number,
    i.cost * (RUN_TIME.byKey[i.key] ?? 1) * (scenario.cases[i.key].law?.gauss_newton ? RUN_TIME.gaussNewton : 1)]));
}

/**
 * The expected wall time (s) of running `scenario` to its horizon on the workers: its
 * enabled cases split as the runner splits them (`splitCases` on `caseCosts`), the split's
 * `makespan` per step on `cores` cores times the steps, plus `RUN_TIME.fixed`.
 * @param {object} scenario a normalized scenario (a preset's)
 * @param {object[]} infos caseInfo
 * @param {number} droneCost
 * @param {{ cores?: number, maxWorkers?: number }} [opts] as the runner's
 */
export function expectedSeconds(scenario, infos, droneCost, { cores = 2, maxWorkers = 2 } = {}) {
  const costs = caseCosts(scenario, infos);
  const numbers = Object.keys(costs).map(Number);
  const groups = splitCases(numbers, infos, droneCost, { cores, maxWorkers, costs });
  const loads = groups.map((g) => droneCost + g.reduce((s, n) => s + costs[n], 0));
  return RUN_TIME.fixed + (scenario.horizon / scenario.dt) * makespan(loads, cores) * RUN_TIME.perUnitStep;
}

/** `seconds` as the presets say it: "about N s" (whole seconds, at least 1). */
export const aboutSeconds = (seconds) => `about ${Math.max(1, Math.round(seconds))} s`;

/**
 * Which worker gets which group: the groups (from `splitCases`) in the order that keeps the
 * most cases on the worker that already holds them (`held[i]`: the case numbers worker i
 * holds), so that a change of the split re-runs as little as possible. Ties keep the order
 * (the first of the orders tried, which start from the given one). Returns one group per
 * worker (`[]` for an idle one).
 * @param {number[][]} groups
 * @param {number[][]} held
 * @returns {number[][]}
 */
export function assignGroups(groups, held) {
  const k = held.length;
  const padded = Array.from({ length: k }, (_, i) => groups[i] ?? []);
  const keep = (order) => order.reduce((sum, g, i) => sum + g.filter((n) => held[i].includes(n)).length, 0);
  let best = padded;
  let most = keep(padded);
  // Every order of the groups over the workers (k ≤ MAX_WORKERS: at most 24).
  const permute = (rest, order) => {
    if (!rest.length) {
      const kept = keep(order);
      if (kept > most) [best, most] = [order, kept];
      return;
    }
    rest.forEach((g, i) => permute([...rest.slice(0, i), ...rest.slice(i + 1)], [...order, g]));
  };
  permute(padded, []);
  return best;
}

/** A copy of `scenario` with only the cases `numbers` enabled. */
export function scenarioWith(scenario, infos, numbers) {
  const s = structuredClone(scenario);
  for (const i of infos) if (s.cases[i.key]) s.cases[i.key].enabled = numbers.includes(i.number);
  return s;
}

const WORDS = ['zero', 'one', 'two', 'three', 'four', 'five', 'six', 'seven', 'eight', 'nine'];

/**
 * The preset buttons for the core's `presetNames()`: per family (the paper's, "nine"), its
 * one-case presets (`case2`, `nine-case2`) in case order, then the family's all-cases preset
 * (`paper`, `nine`); any other name as it is, at the end.
 * @param {string[]} names
 * @returns {{ id: string, label: string }[]}
 */
export function presetButtons(names) {
  const families = [['paper', '', 'Paper'], ['nine', 'nine-', 'All nine']];
  const out = [];
  const used = new Set();
  for (const [all, prefix, title] of families) {
    const single = names
      .map((id) => [id, new RegExp(`^${prefix}case(\\d+)$`).exec(id)])
      .filter(([, m]) => m)
      .sort((a, b) => Number(a[1][1]) - Number(b[1][1]));
    for (const [id, m] of single) {
      out.push({ id, label: `${title}: Case ${m[1]}` });
      used.add(id);
    }
    if (names.includes(all)) {
      out.push({ id: all, label: `${title}: all ${WORDS[single.length] ?? single.length}` });
      used.add(all);
    }
  }
  const LABELS = {
    robust: 'Robust: all three (Gauss–Newton)',
    payload: 'Payload drop: all three (Gauss–Newton)',
    intent: 'Intent change: all three',
    compare: 'Compare: paper + Kalman',
    'compare-nine': 'Compare: all nine + Kalman',
    'compare-robust': 'Compare: robust + Kalman',
  };
  for (const id of names) if (!used.has(id)) out.push({ id, label: LABELS[id] ?? id });
  return out;
}
