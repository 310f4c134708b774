// Unit tests of the pure parts of the page's runner and state (no browser, no wasm): the
// merge of the workers' parts, the mirror update after a partial re-run, the worker split
// by cost and the assignment of groups to workers.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { mergeResults, applyReply, workerScenario, previewStore } from '../../www/runner.js';
import { splitCases, makespan, caseCosts, expectedSeconds, RUN_TIME, scenarioWith, emptyStore, appendHistory, digestStore, caseStyles, CASE_PALETTE } from '../../www/state.js';

const INFOS = [
  { number: 1, key: 'physics', name: 'physics', label: 'C1', theory: ['lyapunov', 'E_norm', 'mu1'], cost: 5400 },
  { number: 2, key: 'admittance', name: 'admittance', label: 'C2', theory: ['lyapunov'], cost: 9100 },
  { number: 3, key: 'nested', name: 'nested admittance', label: 'C3', theory: ['lyapunov'], cost: 8200 },
];
const DRONE = 8100;

/** A fake history of `n` samples for the drone and the cases `nums`, values tagged by `tag`. */
function history(n, nums, tag, { drone = true, short = {} } = {}) {
  const series = (id) => Float64Array.from({ length: n }, (_, j) => tag * 1000 + id + j / 1e3);
  const cut = (a, num) => (short[num] ? a.slice(0, short[num]) : a);
  const h = { n, cases: {} };
  if (drone) {
    h.t = Float64Array.from({ length: n }, (_, j) => j * 0.02);
    h.q = [0, 1, 2, 3, 4, 5].map((i) => series(i));
    h.y = [0, 1, 2, 3, 4, 5].map((i) => series(10 + i));
  }
  for (const num of nums) {
    const info = INFOS.find((i) => i.number === num);
    h.cases[num] = {
      w: [0, 1, 2, 3, 4, 5].map((i) => cut(series(100 * num + i), num)),
      thetaHat: Array.from({ length: 9 }, (_, k) => cut(series(100 * num + 20 + k), num)),
      theory: Object.fromEntries(info.theory.map((name, j) => [name, cut(series(100 * num + 40 + j), num)])),
    };
  }
  return h;
}

const top = (time, extra = {}) => ({ time, horizon: 100, done: true, plant_diverged: false, ...extra });
const reply = (h, cases, drone, t = 100) => ({
  rerun: { drone, cases },
  history: h,
  top: top(t),
  reports: Object.fromEntries(cases.map((c) => [c, { case: c, diverged: false, tag: h.cases[c].w[0][0] }])),
});

/** The history of one run of all cases, as a main-thread Playground would give it. */
function fullStore(n, nums, tags) {
  const infos = nums.map((n2) => INFOS.find((i) => i.number === n2));
  const store = emptyStore(infos);
  const h = history(n, [], 0);
  for (const num of nums) h.cases[num] = history(n, [num], tags[num], { drone: false }).cases[num];
  appendHistory(store, infos, h);
  return store;
}

test('mergeResults puts each case from its part, in the given order, and the drone once', () => {
  const a = applyReply(null, reply(history(5, [2], 0), [2], true), {}, [2]);
  const b = applyReply(null, reply(history(5, [1, 3], 0), [1, 3], true), {}, [1, 3]);
  const { store, report } = mergeResults([a, b], [1, 2, 3], INFOS);
  assert.equal(store.n, 5);
  assert.deepEqual(store.t, [0, 0.02, 0.04, 0.06, 0.08]);
  assert.equal(store.w[0][0][0], 100);
  assert.equal(store.w[1][0][0], 200);
  assert.equal(store.w[2][0][0], 300);
  assert.equal(store.thetaHat[2][8][4], 328.004);
  assert.deepEqual(Object.keys(store.theory[0]), ['lyapunov', 'E_norm', 'mu1']);
  assert.deepEqual(report.cases.map((c) => c.case), [1, 2, 3]);
  assert.equal(report.time, 100);
  assert.equal(report.plant_diverged, false);
  // The merged store equals the one of a single full run, bit for bit.
  assert.equal(digestStore(store), digestStore(fullStore(5, [1, 2, 3], { 1: 0, 2: 0, 3: 0 })));
});

test('a partial re-run replaces only its cases; the others and the drone are kept', () => {
  const a0 = applyReply(null, reply(history(5, [2], 0), [2], true), {}, [2]);
  const b0 = applyReply(null, reply(history(5, [1, 3], 0), [1, 3], true), {}, [1, 3]);
  // Case 3 changes: worker b re-runs case 3 only and sends no drone series.
  const b1 = applyReply(b0, reply(history(5, [3], 7, { drone: false }), [3], false), { v: 1 }, [1, 3]);
  assert.equal(b1.drone, b0.drone, 'drone kept');
  assert.equal(b1.cases[1], b0.cases[1], 'case 1 kept');
  assert.notEqual(b1.cases[3], b0.cases[3]);
  assert.deepEqual(b1.scenario, { v: 1 });
  const { store, report } = mergeResults([a0, b1], [1, 2, 3], INFOS);
  assert.equal(digestStore(store), digestStore(fullStore(5, [1, 2, 3], { 1: 0, 2: 0, 3: 7 })));
  assert.equal(report.cases[2].tag, 7300);
  assert.equal(report.cases[0].tag, 100);
  // The old part is unchanged (pure).
  assert.equal(b0.cases[3].w[0][0], 300);
});

test('cases that leave a group are dropped; a reply without data keeps the mirror', () => {
  const b0 = applyReply(null, reply(history(5, [1, 3], 0), [1, 3], true), {}, [1, 3]);
  const b1 = applyReply(b0, { rerun: { drone: false, cases: [] }, history: { cases: {} }, top: null, reports: {} }, {}, [1]);
  assert.deepEqual(Object.keys(b1.cases), ['1']);
  assert.equal(b1.drone, b0.drone);
  assert.deepEqual(b1.top, b0.top, 'top kept when the reply has none');
  assert.throws(() => mergeResults([b1], [1, 3], INFOS), /no part holds case 3/);
  const { report } = mergeResults([b1], [1], [INFOS[0]]);
  assert.deepEqual(report.cases.map((c) => c.case), [1]);
});

test('a diverged case keeps its shorter series; the drone and the others are full length', () => {
  const a = applyReply(null, reply(history(6, [2], 0, { short: { 2: 3 } }), [2], true), {}, [2]);
  const b = applyReply(null, reply(history(6, [1], 0), [1], true), {}, [1]);
  const { store } = mergeResults([a, b], [1, 2], INFOS.slice(0, 2));
  assert.equal(store.n, 6);
  assert.equal(store.w[0][0].length, 6);
  assert.equal(store.w[1][0].length, 3);
  assert.equal(store.theory[1].lyapunov.length, 3);
});

test('a part whose cases all diverged stops early: the longest part has the run\'s drone', () => {
  const short = reply(history(4, [2], 0, { short: { 2: 4 } }), [2], true, 0.06);
  short.reports[2].diverged = true;
  const a = applyReply(null, short, {}, [2]);
  const b = applyReply(null, reply(history(6, [1], 0), [1], true, 0.1), {}, [1]);
  const { store, report } = mergeResults([a, b], [1, 2], INFOS.slice(0, 2));
  assert.equal(store.n, 6);
  assert.equal(store.w[1][0].length, 4);
  assert.equal(report.time, 0.1);
  // Not when the short part's cases are still running: that is a real disagreement.
  const c = applyReply(null, reply(history(4, [2], 0), [2], true, 0.06), {}, [2]);
  assert.throws(() => mergeResults([c, b], [1, 2], INFOS.slice(0, 2)), /disagree on the drone/);
});

test('mergeResults refuses parts that disagree on the drone', () => {
  const a = applyReply(null, reply(history(5, [2], 0), [2], true), {}, [2]);
  const b = applyReply(null, reply(history(4, [1], 0), [1], true), {}, [1]);
  assert.throws(() => mergeResults([a, b], [1, 2], INFOS), /disagree on the drone/);
  const c = applyReply(null, reply(history(5, [1], 0), [1], true, 50), {}, [1]);
  assert.throws(() => mergeResults([a, c], [1, 2], INFOS), /disagree on the drone/);
  assert.throws(() => mergeResults([], [1], INFOS), /no part has the drone/);
});

test('mergeResults: the drone diverged in any part marks the report', () => {
  const a = applyReply(null, reply(history(5, [2], 0), [2], true), {}, [2]);
  const r = reply(history(5, [1], 0), [1], true);
  r.top.plant_diverged = true;
  const b = applyReply(null, r, {}, [1]);
  assert.equal(mergeResults([a, b], [1, 2], INFOS).report.plant_diverged, true);
});

test('splitCases balances by cost, each worker paying its drone; deterministic', () => {
  assert.deepEqual(splitCases([1, 2, 3], INFOS, DRONE), [[1, 3], [2]]);
  assert.deepEqual(splitCases([1, 2], INFOS, DRONE), [[1], [2]]);
  assert.deepEqual(splitCases([2], INFOS, DRONE), [[2]]);
  assert.deepEqual(splitCases([], INFOS, DRONE), []);
  // A fourth case from the core takes part with no code change.
  const four = [...INFOS, { number: 4, key: 'extra', cost: 20000, theory: ['lyapunov'] }];
  assert.deepEqual(splitCases([1, 2, 3, 4], four, DRONE), [[1, 2, 3], [4]]);
  const even = [1, 2, 3, 4].map((number) => ({ number, cost: 1 }));
  assert.deepEqual(splitCases([1, 2, 3, 4], even, 0), [[1, 4], [2, 3]]);
  assert.deepEqual(splitCases([1, 2, 3, 4], even, 0), splitCases([1, 2, 3, 4], even, 0));
});

test('previewStore: the workers\' previews cut to the samples every part has, in case order; null until each has one', () => {
  const part = (group, n, tag) => {
    const infos = group.map((g) => INFOS.find((i) => i.number === g));
    const store = emptyStore(infos);
    appendHistory(store, infos, history(n, group, tag));
    return { group, store };
  };
  const a = part([1, 3], 6, 1);
  const b = part([2], 4, 2);
  const p = previewStore([a, b], [1, 2, 3], INFOS);
  assert.equal(p.n, 4);
  assert.deepEqual(p.t, a.store.t.slice(0, 4));
  assert.deepEqual(p.w[0][2], a.store.w[0][2].slice(0, 4));
  assert.deepEqual(p.w[1][2], b.store.w[0][2]);
  assert.deepEqual(p.w[2][5], a.store.w[1][5].slice(0, 4));
  assert.deepEqual(p.theory[0].mu1, a.store.theory[0].mu1.slice(0, 4));
  assert.deepEqual(p.thetaHat[1][8], b.store.thetaHat[0][8]);
  assert.equal(previewStore([a, { group: [2], store: emptyStore([INFOS[1]]) }], [1, 2, 3], INFOS), null);
  assert.equal(previewStore([], [1], INFOS), null);
});

test('makespan: workers sharing the cores fairly, a finished one handing its share on', () => {
  assert.equal(makespan([5, 3], 2), 5);
  assert.equal(makespan([4, 4, 4], 2), 6);
  // Three on two cores: all at 2/3 until the smallest ends (1.5·2), then one core each.
  assert.equal(makespan([2, 4, 6], 2), 7);
  assert.equal(makespan([2, 4, 6], 1), 12);
  assert.equal(makespan([2, 0, 6], 4), 6);
  assert.equal(makespan([], 2), 0);
});

test('splitCases: more workers than cores where the cases are few and heavy; fewer on ties; never more than asked', () => {
  const heavy = [1, 2, 3].map((number) => ({ number, cost: 50000 }));
  // Two workers: 2 loads on the busier; three on two cores: 1.5 loads (plus the drones).
  assert.deepEqual(splitCases([1, 2, 3], heavy, DRONE, { cores: 2, maxWorkers: 2 }), [[1, 3], [2]]);
  assert.deepEqual(splitCases([1, 2, 3], heavy, DRONE, { cores: 2, maxWorkers: 4 }), [[1], [2], [3]]);
  assert.deepEqual(splitCases([1, 2, 3], heavy, DRONE, { cores: 4, maxWorkers: 4 }), [[1], [2], [3]]);
  // The paper's cases: a third worker's drone costs more than it saves on two cores.
  assert.deepEqual(splitCases([1, 2, 3], INFOS, DRONE, { cores: 2, maxWorkers: 4 }), [[1, 3], [2]]);
  assert.deepEqual(splitCases([1, 2, 3], INFOS, DRONE, { cores: 2, maxWorkers: 1 }), [[1, 2, 3]]);
  // Costs given per case (the law's weight) override caseInfo's.
  assert.deepEqual(splitCases([1, 2, 3], INFOS, DRONE, { cores: 2, maxWorkers: 4, costs: { 1: 40000, 2: 60000, 3: 60000 } }), [[1], [2], [3]]);
  // Equal loads either way: the fewer workers.
  assert.deepEqual(splitCases([1, 2], [1, 2].map((number) => ({ number, cost: 1 })), 0, { cores: 1, maxWorkers: 4 }), [[1, 2]]);
  const five = [1, 2, 3, 4, 5].map((number) => ({ number, cost: number * 1000 }));
  for (const maxWorkers of [1, 2, 3, 4]) {
    const g = splitCases([1, 2, 3, 4, 5], five, DRONE, { cores: 2, maxWorkers });
    assert.ok(g.length <= maxWorkers);
    assert.deepEqual(g.flat().sort(), [1, 2, 3, 4, 5]);
  }
});

test('expectedSeconds follows the split: robust on two cores is shorter with three workers', () => {
  const infos = INFOS;
  const robust = { horizon: 100, dt: 0.001, cases: Object.fromEntries(infos.map((i) => [i.key, { enabled: true, law: { gauss_newton: {} } }])) };
  const g = RUN_TIME.gaussNewton;
  assert.deepEqual(caseCosts(robust, infos), { 1: 5400 * g, 2: 9100 * g, 3: 8200 * g });
  const two = expectedSeconds(robust, infos, DRONE, { cores: 2, maxWorkers: 2 });
  const three = expectedSeconds(robust, infos, DRONE, { cores: 2, maxWorkers: 4 });
  assert.ok(three < two, `${three} < ${two}`);
});

const base = () => ({
  seed: 1,
  dt: 0.001,
  metrics_start: 0,
  monitor_window: 10,
  noise: { position_mean_abs: [0.1, 0.1, 0.005, 0.005, 0.005, 0.005] },
  cases: {
    physics: { enabled: true, gamma: [1, 1, 1, 1, 1, 1, 1, 1, 1] },
    admittance: { enabled: true, gamma: [2, 2, 2, 2, 2, 2, 2, 2, 2] },
    nested: { enabled: true, gamma: [3, 3, 3, 3, 3, 3, 3, 3, 3] },
  },
});

test('scenarioWith enables exactly the given cases and leaves the input alone', () => {
  const s = base();
  const g = scenarioWith(s, INFOS, [1, 3]);
  assert.deepEqual([g.cases.physics.enabled, g.cases.admittance.enabled, g.cases.nested.enabled], [true, false, true]);
  assert.equal(s.cases.admittance.enabled, true);
});

test('caseStyles: names, labels and Okabe–Ito colours by position in caseInfo', () => {
  const four = [...INFOS, { number: 4, name: 'extra', label: 'C4' }];
  const st = caseStyles(four);
  assert.deepEqual(st[1], { name: 'Case 1 physics', label: 'C1', color: CASE_PALETTE[0] });
  assert.equal(st[4].color, CASE_PALETTE[3]);
  assert.equal(new Set(Object.values(st).map((x) => x.color)).size, 4);
});

test('appendHistory: incremental chunks give the same store as one read', () => {
  const infos = INFOS;
  const whole = emptyStore(infos);
  appendHistory(whole, infos, history(6, [1, 2, 3], 0));
  const parts = emptyStore(infos);
  const h = history(6, [1, 2, 3], 0);
  const slice = (h2, from, to) => ({
    n: to,
    t: h2.t.slice(from, to),
    q: h2.q.map((a) => a.slice(from, to)),
    y: h2.y.map((a) => a.slice(from, to)),
    cases: Object.fromEntries(Object.entries(h2.cases).map(([k, c]) => [k, {
      w: c.w.map((a) => a.slice(from, to)),
      thetaHat: c.thetaHat.map((a) => a.slice(from, to)),
      theory: Object.fromEntries(Object.entries(c.theory).map(([n, a]) => [n, a.slice(from, to)])),
    }])),
  });
  appendHistory(parts, infos, slice(h, 0, 2));
  appendHistory(parts, infos, slice(h, 2, 6));
  assert.equal(parts.n, 6);
  assert.equal(digestStore(parts), digestStore(whole));
  const other = emptyStore(infos);
  appendHistory(other, infos, history(6, [1, 2, 3], 1));
  assert.notEqual(digestStore(other), digestStore(whole));
});

test('the state object declares every field up front: adding one throws', async () => {
  const { createState } = await import('../../www/state.js');
  const s = createState();
  s.scenario = {};
  assert.throws(() => { s.somethingNew = 1; }, TypeError);
});

test('assignGroups keeps cases on the worker that holds them; ties keep the order', async () => {
  const { assignGroups } = await import('../../www/state.js');
  // Case 1 disabled: the split [[2], [3]] goes to the workers that already hold 2 and 3.
  assert.deepEqual(assignGroups([[2], [3]], [[1, 3], [2]]), [[3], [2]]);
  assert.deepEqual(assignGroups([[1, 3], [2]], [[1, 3], [2]]), [[1, 3], [2]]);
  assert.deepEqual(assignGroups([[1, 3], [2]], [[], []]), [[1, 3], [2]]);
  assert.deepEqual(assignGroups([[2]], [[1, 3], [2]]), [[], [2]]);
  assert.deepEqual(assignGroups([[2]], [[], []]), [[2], []]);
  // Three workers: each group to the worker holding most of it.
  assert.deepEqual(assignGroups([[1], [2], [3]], [[3], [1], [2]]), [[3], [1], [2]]);
  assert.deepEqual(assignGroups([[1], [2], [3]], [[1, 3], [2], []]), [[1], [2], [3]]);
  assert.deepEqual(assignGroups([[1, 3], [2]], [[2], [], [1, 3]]), [[2], [], [1, 3]]);
});

test('presetButtons: the core\'s preset names in page order with readable labels', async () => {
  const { presetButtons } = await import('../../www/state.js');
  const names = ['paper', 'case1', 'case2', 'case3', 'nine', 'nine-case1', 'nine-case2', 'nine-case3'];
  assert.deepEqual(presetButtons(names), [
    { id: 'case1', label: 'Paper: Case 1' },
    { id: 'case2', label: 'Paper: Case 2' },
    { id: 'case3', label: 'Paper: Case 3' },
    { id: 'paper', label: 'Paper: all three' },
    { id: 'nine-case1', label: 'All nine: Case 1' },
    { id: 'nine-case2', label: 'All nine: Case 2' },
    { id: 'nine-case3', label: 'All nine: Case 3' },
    { id: 'nine', label: 'All nine: all three' },
  ]);
  const more = presetButtons(['case4', 'paper', 'case1', 'hover']);
  assert.deepEqual(more.map((b) => b.label), ['Paper: Case 1', 'Paper: Case 4', 'Paper: all two', 'hover']);
});

test('an embed whose panels draw no forecast runs without them; the full page runs the scenario as it is', () => {
  const scenario = { horizon: 20, forecast: { enabled: true, every: 1, horizons: [1, 2, 5], start: 4 } };
  const embed = (plots) => workerScenario(scenario, { embed: true, plots });
  assert.deepEqual(embed(['states', 'errors']), { horizon: 20, forecast: { enabled: false, every: 1, horizons: [1, 2, 5], start: 4 } });
  for (const plots of [['path'], ['theta', 'forecast'], ['tables']]) assert.equal(embed(plots), scenario, plots.join());
  assert.equal(workerScenario(scenario, { embed: false, plots: ['states'] }), scenario);
  assert.equal(scenario.forecast.enabled, true, 'the page\'s scenario is not changed');
});
