// A thin façade over the WebAssembly core (./pkg/cloe_drone.js): loading, the case table,
// the θ and coordinate labels, and reading a Playground's history into plain arrays. Every
// other page module gets the core through here, so a change of the wasm API is handled in
// this one file.
import init, * as wasm from './pkg/cloe_drone.js';

export const { Playground, preset, normalizeScenario, paperTables } = wasm;

// ------------------------------------------------------------- legacy API (until "wasm API:")
// The core before `caseInfo()`/`labels()`: the same table, kept here only. Remove once the
// page runs on a core that exports both (`hasCaseApi`).

/** Relative per-step costs (callgrind instructions, README "Cost model") for the old core. */
const LEGACY_COST = { drone: 8100, 1: 5400, 2: 9100, 3: 8200 };

function legacyCaseInfo() {
  const paper = wasm.paperTables();
  const row = (i) => ({ table2: paper.table2[i], table3: paper.table3[i] });
  return [
    { number: 1, key: 'physics', name: 'physics', label: 'C1', measures: 'q, q̇', summary: '', paper: row(0), theory: ['lyapunov', 'E_norm', 'mu1'], cost: LEGACY_COST[1] },
    { number: 2, key: 'admittance', name: 'admittance', label: 'C2', measures: 'q', summary: '', paper: row(1), theory: ['lyapunov'], cost: LEGACY_COST[2] },
    { number: 3, key: 'nested', name: 'nested admittance', label: 'C3', measures: 'q', summary: '', paper: row(2), theory: ['lyapunov'], cost: LEGACY_COST[3] },
  ];
}

const LEGACY_LABELS = {
  theta: [['θ1', '1/m'], ['θ2', 'A/m'], ['θ3', '1/Ixx'], ['θ4', '1/Iyy'], ['θ5', '1/Izz'], ['θ6', '(Iyy−Izz)/Ixx'],
    ['θ7', '(Izz−Ixx)/Iyy'], ['θ8', '(Ixx−Iyy)/Izz'], ['θ9', 'g']].map(([symbol, name]) => ({ symbol, name })),
  coords: [['x', 'm'], ['y', 'm'], ['z', 'm'], ['φ', 'rad'], ['θ', 'rad'], ['ψ', 'rad']].map(([name, unit]) => ({ name, unit })),
  droneCost: LEGACY_COST.drone,
};

/** Whether the loaded core describes its cases itself (`caseInfo`, `labels`). */
export const hasCaseApi = typeof wasm.caseInfo === 'function' && typeof wasm.labels === 'function';
/** Whether `Playground.update(scenario)` re-runs only the changed cases. */
export const hasUpdate = typeof wasm.Playground?.prototype?.update === 'function';

// ------------------------------------------------------------- loading

/**
 * Loads the core: from a compiled `WebAssembly.Module` (shared with workers) or, without
 * one, by fetching the .wasm next to the package. Resolves to the module.
 * @param {WebAssembly.Module} [module]
 * @returns {Promise<WebAssembly.Module>}
 */
export async function load(module) {
  const m = module ?? await WebAssembly.compileStreaming(fetch(new URL('./pkg/cloe_drone_bg.wasm', import.meta.url)));
  await init({ module_or_path: m });
  return m;
}

let infoCache = null;
let labelCache = null;

/**
 * Every registered case, enabled or not, in the core's order:
 * `{ number, key, name, label, measures, summary, paper: { table2, table3 } | null, theory, cost }`.
 * @returns {object[]}
 */
export function caseInfo() {
  infoCache ??= hasCaseApi ? wasm.caseInfo() : legacyCaseInfo();
  return infoCache;
}

/**
 * `{ theta: [{ symbol, name }] (9), coords: [{ name, unit }] (6), droneCost }`.
 * @returns {object}
 */
export function labels() {
  labelCache ??= hasCaseApi ? wasm.labels() : LEGACY_LABELS;
  return labelCache;
}

/**
 * The core's error as `{ message, field, kind }`; `field` is the JSON path of the bad field
 * ("" for the whole scenario) or null if the error names none.
 * @param {unknown} e
 */
export function coreError(e) {
  return { message: String(e?.message ?? e), field: typeof e?.field === 'string' ? e.field : null, kind: e?.kind ?? null };
}

// ------------------------------------------------------------- history

/**
 * One theory series of a case: `which` indexes the case's `caseInfo().theory`.
 * (The old core had `lyapunov()` apart and `theory(c, 0|1)` = ‖E‖, μ1 of Case 1.)
 */
function theorySeries(pg, c, which, from) {
  if (hasCaseApi) return pg.theory(c, which, from);
  return which === 0 ? pg.lyapunov(c, from) : pg.theory(c, which - 1, from);
}

/**
 * Reads a Playground's recorded history from sample `from` on (0: all of it).
 * `cases` lists the enabled cases' `caseInfo()` entries in the Playground's order
 * (see `enabledInfos`); `only` (case numbers) limits which cases are read.
 * Returns Float64Arrays (transferable):
 * `{ n, t, q: [6], y: [6], cases: { [number]: { w: [6], th: [9], theory: { name: series } } } }`.
 * A case's series can be shorter than `t` (it stopped when it diverged): its `from` is
 * clamped to its own length by the core.
 * @param {object} pg a Playground
 * @param {object[]} cases
 * @param {{ from?: number, only?: number[] | null, drone?: boolean }} [opts]
 */
export function readHistory(pg, cases, { from = 0, only = null, drone = true, fromOf = () => from } = {}) {
  const coords = [0, 1, 2, 3, 4, 5];
  const out = { n: pg.historyLength(), cases: {} };
  if (drone) {
    out.t = pg.t(from);
    out.q = coords.map((i) => pg.trueState(i, from));
    out.y = coords.map((i) => pg.measured(i, from));
  }
  cases.forEach((info, c) => {
    if (only && !only.includes(info.number)) return;
    const f = fromOf(info.number);
    out.cases[info.number] = {
      w: coords.map((i) => pg.output(c, i, f)),
      th: Array.from({ length: 9 }, (_, k) => pg.thetaHat(c, k, f)),
      theory: Object.fromEntries(info.theory.map((name, j) => [name, theorySeries(pg, c, j, f)])),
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
  if (h.t) arrays.push(h.t, ...h.q, ...h.y);
  for (const c of Object.values(h.cases)) arrays.push(...c.w, ...c.th, ...Object.values(c.theory));
  return arrays.map((a) => a.buffer);
}
