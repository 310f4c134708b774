// A thin façade over the WebAssembly core (./pkg/cloe_drone.js): loading, the case table
// (caseInfo), the θ and coordinate labels, errors, and reading a Playground's history into
// plain arrays. The page's other modules get the core through here (runner.js gets it
// passed in), so a change of the wasm API is handled in this one file.
import init, * as wasm from './pkg/cloe_drone.js';

export const { Playground, SweepRunner, CramerRao, Refiner, FamilyRunner, preset, presetNames, normalizeScenario, paperTables } = wasm;

/**
 * Loads the core: from a compiled `WebAssembly.Module` (shared with workers) or, without
 * one, by fetching the .wasm next to the package. Resolves to the module.
 * @param {WebAssembly.Module} [module]
 * @returns {Promise<WebAssembly.Module>}
 */
export async function load(module) {
  const m = module ?? await WebAssembly.compileStreaming(fetch(new URL('./pkg/cloe_drone_bg.wasm', import.meta.url)));
  instance = await init({ module_or_path: m });
  return m;
}

let instance = null;

/** Bytes of this thread's WebAssembly memory (the most the core has held here; 0 before `load`). */
export function memoryBytes() {
  return instance?.memory.buffer.byteLength ?? 0;
}

let infoCache = null;
let labelCache = null;

/**
 * Every registered case, enabled or not, in the core's order:
 * `{ number, key, name, label, measures, summary, paper: { table2, table3 } | null, theory, cost }`.
 * @returns {object[]}
 */
export function caseInfo() {
  infoCache ??= wasm.caseInfo();
  return infoCache;
}

/**
 * `{ theta: [{ symbol, name }] (9), coords: [{ name, key, unit }] (6), droneCost }`; the
 * page's only source of these names.
 * @returns {object}
 */
export function labels() {
  labelCache ??= wasm.labels();
  return labelCache;
}

/**
 * The core's error as `{ message, field, kind }`: the core's `Error` carries `.field` (the
 * JSON path of the bad field, "" for the whole scenario) and `.kind`; anything else thrown
 * (not from the core) has `field` and `kind` null.
 * @param {unknown} e
 */
export function coreError(e) {
  return { message: String(e?.message ?? e), field: typeof e?.field === 'string' ? e.field : null, kind: e?.kind ?? null };
}

/**
 * Whether `e` is a trap of the WebAssembly module (a panic, out of memory, a bad access):
 * after one its instance may be unusable (recover.js).
 * @param {unknown} e
 */
export function isTrap(e) {
  return e instanceof WebAssembly.RuntimeError || /RuntimeError|unreachable|out of memory|memory access out of bounds/i.test(String(e?.message ?? e));
}

// ------------------------------------------------------------- report

/**
 * A Playground's report (`pg.report()`) with each case's part of the tracking of the
 * drone's parameter changes (`pg.tracking()`, only with `plant.events`) as that case's
 * `tracking`: `[{ event, start, end, window_end, params: [{ theta, truth_before,
 * truth_after, recovery_s, peak_error_pct, integrated_error_pct_s }] }]`. Per case, so that
 * the page's merge of the workers' parts (each its own cases) keeps it with the case.
 * @param {object} pg a Playground
 */
export function reportOf(pg) {
  const r = pg.report();
  const events = pg.tracking();
  if (events.length) {
    for (const c of r.cases) {
      c.tracking = events.map(({ cases, ...e }) => ({ ...e, params: cases.find((x) => x.case === c.case)?.params ?? [] }));
    }
  }
  return r;
}

// ------------------------------------------------------------- history

/**
 * Reads a Playground's recorded history from sample `from` on (0: all of it).
 * `cases` lists the enabled cases' `caseInfo()` entries in the Playground's order
 * (see `enabledInfos`); `only` (case numbers) limits which cases are read.
 * Returns Float64Arrays (transferable):
 * `{ n, t, q: [6], y: [6], thetaTrue: [9] (true Θ(t), empty when constant), cases: { [number]: { w: [6], thetaHat: [9], theory: { name: series }, forecastPaths } } }`,
 * `forecastPaths` the case's recorded forecast paths, whole (`pg.forecastPaths`: `[n, m, t_0…t_{n−1},
 * x, y, z, …]`, `[0, 0]` without forecasts; see `forecastAt`).
 * A case's series can be shorter than `t` (it stopped when it diverged): its `from` is
 * clamped to its own length by the core. `parts` (null: all) lists the series to read among
 * `q`, `y`, `w`, `thetaHat` (with the true Θ(t)) and `theory`; the others are empty.
 * `forecasts` false leaves the forecast paths out (null).
 * @param {object} pg a Playground
 * @param {object[]} cases
 * @param {{ from?: number, only?: number[] | null, drone?: boolean }} [opts]
 */
export function readHistory(pg, cases, { from = 0, only = null, drone = true, fromOf = () => from, parts = null, forecasts = true } = {}) {
  const coords = [0, 1, 2, 3, 4, 5];
  const out = { n: pg.historyLength(), cases: {} };
  // A series left out by `parts` is read as empty (an embed reads what its panels draw).
  const read = (part, get) => (!parts || parts.includes(part) ? get() : new Float64Array(0));
  if (drone) {
    out.t = pg.t(from);
    out.q = coords.map((i) => read('q', () => pg.trueState(i, from)));
    out.y = coords.map((i) => read('y', () => pg.measured(i, from)));
    // The true Θ(t): empty unless the drone's parameters change (plant.events).
    out.thetaTrue = Array.from({ length: 9 }, (_, k) => read('thetaHat', () => pg.thetaTrue(k, from)));
  }
  cases.forEach((info, c) => {
    if (only && !only.includes(info.number)) return;
    const f = fromOf(info.number);
    out.cases[info.number] = {
      w: coords.map((i) => read('w', () => pg.output(c, i, f))),
      thetaHat: Array.from({ length: 9 }, (_, k) => read('thetaHat', () => pg.thetaHat(c, k, f))),
      theory: Object.fromEntries(info.theory.map((name, j) => [name, read('theory', () => pg.theory(c, j, f))])),
      forecastPaths: forecasts ? pg.forecastPaths(c) : null,
    };
  });
  return out;
}

/** The `caseInfo()` entries of a Playground's enabled cases, in its order. */
export function enabledInfos(pg) {
  const nums = Array.from(pg.caseNumbers());
  return nums.map((n) => caseInfo().find((i) => i.number === n));
}

/** The ArrayBuffers of a `readHistory` result, to transfer it to another thread. */
export function buffersOf(h) {
  const arrays = [];
  if (h.t) arrays.push(h.t, ...h.q, ...h.y, ...(h.thetaTrue ?? []));
  for (const c of Object.values(h.cases)) arrays.push(...c.w, ...c.thetaHat, ...Object.values(c.theory), ...(c.forecastPaths ? [c.forecastPaths] : []));
  return [...new Set(arrays.map((a) => a.buffer))];
}
