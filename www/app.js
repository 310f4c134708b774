// cloe-drone playground: wires the WebAssembly core to the controls, plots and URL.
import init, { Playground, preset, normalizeScenario, paperTables } from './pkg/cloe_drone.js';
import { readUrl, encodeScenario, PLOTS } from './url.js';
import { TimePlot, COLORS, CASE_NAMES, CASE_SHORT } from './plots.js';
import { Path3D } from './path3d.js';
import { renderControls, markInvalid } from './controls.js';
import { renderTables, renderSweep } from './tables.js';

const PRESETS = [
  { id: 'case1', label: 'Paper: Case 1' },
  { id: 'case2', label: 'Paper: Case 2' },
  { id: 'case3', label: 'Paper: Case 3' },
  { id: 'paper', label: 'Paper: all three' },
  { id: 'nine-case1', label: 'All nine: Case 1' },
  { id: 'nine-case2', label: 'All nine: Case 2' },
  { id: 'nine-case3', label: 'All nine: Case 3' },
  { id: 'nine', label: 'All nine: all three' },
];
const COORD = ['x (m)', 'y (m)', 'z (m)', 'φ (rad)', 'θ (rad)', 'ψ (rad)'];
const THETA = ['θ1 = 1/m', 'θ2 = A/m', 'θ3 = 1/Ixx', 'θ4 = 1/Iyy', 'θ5 = 1/Izz', 'θ6 = (Iyy−Izz)/Ixx', 'θ7 = (Izz−Ixx)/Iyy', 'θ8 = (Ixx−Iyy)/Izz', 'θ9 = g'];
/** Time budget of one slice of a run before yielding to the browser (ms). */
const SLICE_MS = 60;
/** Redraw period while playing (ms). */
const DRAW_MS = 100;

const $ = (id) => document.getElementById(id);

const state = {
  scenario: null,
  pg: null,
  cases: [],
  store: null,
  plots: null,
  playing: false,
  token: 0,
  paper: null,
  view: { embed: false, plots: PLOTS.slice() },
  /** Report of the last run done by the workers (null when the display follows `pg`). */
  report: null,
  /** Two module workers for parallel re-runs, or null (fallback: main thread). */
  workers: null,
  messages: { url: [], config: null, run: [] },
};

// ---------------------------------------------------------------- messages

function renderMessages() {
  const box = $('messages');
  box.replaceChildren();
  const add = (kind, text) => {
    const p = document.createElement('p');
    p.className = `msg ${kind}`;
    p.textContent = text;
    box.appendChild(p);
  };
  for (const m of state.messages.url) add('error', m);
  if (state.messages.config) add('error', state.messages.config);
  for (const m of state.messages.run) add('warn', m);
}

function fieldOf(message) {
  const m = /field `([^`]*)`/.exec(message);
  return m ? m[1] : null;
}

// ---------------------------------------------------------------- data store

function emptyStore(ncases) {
  return {
    n: 0,
    t: [],
    q: Array.from({ length: 6 }, () => []),
    y: Array.from({ length: 6 }, () => []),
    w: Array.from({ length: ncases }, () => Array.from({ length: 6 }, () => [])),
    th: Array.from({ length: ncases }, () => Array.from({ length: 9 }, () => [])),
    lyap: Array.from({ length: ncases }, () => []),
    enorm: [],
    mu1: [],
  };
}

function append(dst, src) {
  for (let i = 0; i < src.length; i++) dst.push(src[i]);
}

/** Copies what the core recorded since the last pull. */
function pull() {
  const { pg, store } = state;
  const len = pg.historyLength();
  if (len === store.n) return;
  const from = store.n;
  append(store.t, pg.t(from));
  for (let i = 0; i < 6; i++) {
    append(store.q[i], pg.trueState(i, from));
    append(store.y[i], pg.measured(i, from));
  }
  state.cases.forEach((_, c) => {
    for (let i = 0; i < 6; i++) append(store.w[c][i], pg.output(c, i, Math.min(from, store.w[c][i].length)));
    for (let k = 0; k < 9; k++) append(store.th[c][k], pg.thetaHat(c, k, Math.min(from, store.th[c][k].length)));
    append(store.lyap[c], pg.lyapunov(c, Math.min(from, store.lyap[c].length)));
    if (state.cases[c] === 1) {
      append(store.enorm, pg.theory(c, 1, Math.min(from, store.enorm.length)));
      append(store.mu1, pg.theory(c, 2, Math.min(from, store.mu1.length)));
    }
  });
  store.n = len;
}

function padded(arr, n) {
  if (arr.length === n) return arr;
  const out = arr.slice(0, n);
  while (out.length < n) out.push(null);
  return out;
}

// ---------------------------------------------------------------- plots

function destroyPlots() {
  if (!state.plots) return;
  for (const p of [...state.plots.states, ...state.plots.theta, ...state.plots.errors]) p.u.destroy();
  for (const id of ['states-grid', 'theta-grid', 'errors-grid']) $(id).replaceChildren();
}

function buildPlots() {
  destroyPlots();
  const cases = state.cases;
  const caseSeries = cases.map((c) => ({ label: CASE_SHORT[c], color: COLORS.cases[c], width: 1.6 }));
  const states = COORD.map((name) =>
    new TimePlot($('states-grid'), {
      title: name,
      unit: name,
      sync: 'states',
      series: [
        { label: 'true', color: COLORS.truth, width: 1.6 },
        { label: 'meas', color: COLORS.measured, width: 1 },
        ...caseSeries,
      ],
    }));
  const theta = THETA.map((name) =>
    new TimePlot($('theta-grid'), {
      title: name,
      unit: '',
      height: 170,
      sync: 'theta',
      series: [{ label: 'true', color: COLORS.truth, width: 1.2, dash: [6, 4] }, ...caseSeries],
    }));
  const errors = ['‖w − q‖ position (m)', '‖w − q‖ attitude (rad)'].map((name) =>
    new TimePlot($('errors-grid'), { title: name, unit: name.includes('m)') ? 'm' : 'rad', sync: 'errors', series: caseSeries }));
  if (cases.includes(1)) {
    errors.push(new TimePlot($('errors-grid'), {
      title: 'Theorem 1: ‖E‖ of C1 against its practical bound μ1',
      unit: 'log scale',
      sync: 'errors',
      log: true,
      series: [
        { label: '‖E‖', color: COLORS.cases[1], width: 1.6 },
        { label: 'μ1', color: COLORS.truth, width: 1.2, dash: [6, 4] },
      ],
    }));
  }
  errors.push(new TimePlot($('errors-grid'), {
    title: 'Lyapunov V (eq. 9, C1), W (eq. 23, C2/C3)',
    unit: 'log scale',
    sync: 'errors',
    log: true,
    series: caseSeries,
  }));
  if (!state.path) state.path = new Path3D($('path3d'));
  state.plots = { states, theta, errors };
  renderLegend();
  resizeAll();
}

function renderLegend() {
  const box = $('path-legend');
  box.replaceChildren();
  const items = [['true', COLORS.truth], ['measured (meas)', 'rgb(120,130,140)'], ...state.cases.map((c) => [`${CASE_SHORT[c]}: ${CASE_NAMES[c]}`, COLORS.cases[c]])];
  for (const [label, color] of items) {
    const s = document.createElement('span');
    const sw = document.createElement('i');
    sw.style.background = color;
    s.appendChild(sw);
    s.appendChild(document.createTextNode(label));
    box.appendChild(s);
  }
}

function resizeAll() {
  if (!state.plots) return;
  for (const p of [...state.plots.states, ...state.plots.theta, ...state.plots.errors]) p.resize();
  state.path?.resize();
}

function drawAll() {
  const { store, plots, cases } = state;
  if (!plots) return;
  const n = store.n;
  const t = store.t;
  if (visible('states')) {
    plots.states.forEach((p, i) => {
      p.setData(t, [store.q[i], store.y[i], ...cases.map((_, c) => padded(store.w[c][i], n))]);
    });
  }
  if (visible('theta')) {
    const truth = state.scenarioTheta;
    plots.theta.forEach((p, k) => {
      p.setData(t, [new Array(n).fill(truth[k]), ...cases.map((_, c) => padded(store.th[c][k], n))]);
    });
  }
  if (visible('errors')) {
    const norms = (lo) => cases.map((_, c) => {
      const out = new Array(n).fill(null);
      const m = store.w[c][0].length;
      for (let j = 0; j < m; j++) {
        let s = 0;
        for (let i = lo; i < lo + 3; i++) { const d = store.w[c][i][j] - store.q[i][j]; s += d * d; }
        out[j] = Math.sqrt(s);
      }
      return out;
    });
    plots.errors[0].setData(t, norms(0));
    plots.errors[1].setData(t, norms(3));
    const positive = (a) => padded(a.map((v) => (v > 0 ? v : null)), n);
    let next = 2;
    if (cases.includes(1)) plots.errors[next++].setData(t, [positive(store.enorm), positive(store.mu1)]);
    plots.errors[next].setData(t, cases.map((_, c) => positive(store.lyap[c])));
  }
  if (visible('path')) {
    state.path.setData([
      { label: 'measured', color: 'rgba(120,130,140,0.35)', xs: store.y[0], ys: store.y[1], zs: store.y[2], dots: 3 },
      { label: 'true', color: COLORS.truth, xs: store.q[0], ys: store.q[1], zs: store.q[2], width: 2 },
      ...cases.map((c, i) => ({ label: CASE_NAMES[c], color: COLORS.cases[c], xs: store.w[i][0], ys: store.w[i][1], zs: store.w[i][2], width: 1.4 })),
    ]);
  }
  const report = state.report ?? state.pg.report();
  if (visible('tables')) renderTables($('tables'), report, state.paper, state.isPaper);
  state.messages.run = report.cases
    .filter((c) => c.diverged)
    .map((c) => `Case ${c.case} (${CASE_NAMES[c.case]}) diverged at t = ${c.divergence.time.toFixed(3)} s and was stopped: ${c.divergence.reason}. Its curves end there.`);
  if (report.plant_diverged) state.messages.run.push('The simulated drone itself diverged; the run was stopped.');
  renderMessages();
  updateClock();
}

function visible(name) {
  return state.view.plots.includes(name);
}

// ---------------------------------------------------------------- running

function updateClock() {
  const pg = state.pg;
  $('clock').textContent = `t = ${pg.time().toFixed(2)} s / ${state.scenario.horizon} s`;
  $('progress').value = pg.progress();
}

const channel = new MessageChannel();
const waiting = [];
channel.port1.onmessage = () => waiting.shift()?.();
function yieldToBrowser() {
  return new Promise((r) => { waiting.push(r); channel.port2.postMessage(0); });
}

function showTiming(steps, wall, compute, draw, how) {
  $('timing').textContent = `${state.cases.length} case${state.cases.length > 1 ? 's' : ''} × ${steps.toLocaleString('en')} steps: ${wall.toFixed(0)} ms`;
  $('timing').title = `wall time of the re-run ${wall.toFixed(1)} ms (${how}): stepping the core ${compute.toFixed(1)} ms, drawing ${draw.toFixed(1)} ms`;
  $('timing').dataset.drawMs = String(draw);
  $('timing').dataset.wallMs = String(wall);
  $('timing').dataset.computeMs = String(compute);
  $('timing').dataset.mode = how;
}

/** Switches the display back to the main-thread Playground after a worker run. */
function followPg() {
  if (!state.report) return;
  state.report = null;
  state.store = emptyStore(state.cases.length);
}

/**
 * Splits the enabled cases over the two workers by their cost (Case 2 is the dearest);
 * every group also simulates the drone.
 */
function caseGroups(cases) {
  if (cases.length < 2) return [cases];
  if (cases.length === 2) return [[cases[0]], [cases[1]]];
  return [[1, 3], [2]];
}

function scenarioFor(cases) {
  const s = structuredClone(state.scenario);
  s.cases.physics.enabled = cases.includes(1);
  s.cases.admittance.enabled = cases.includes(2);
  s.cases.nested.enabled = cases.includes(3);
  return s;
}

let runId = 0;
function runInWorker(worker, scenario) {
  const id = ++runId;
  return new Promise((resolve, reject) => {
    const onMessage = ({ data }) => {
      if (data.id !== id) return;
      worker.removeEventListener('message', onMessage);
      if (data.error) reject(new Error(data.error));
      else resolve(data.out);
    };
    worker.addEventListener('message', onMessage);
    worker.postMessage({ id, scenario });
  });
}

/** Runs to the horizon on both cores (one worker per case group), then merges. */
async function runParallel() {
  pause();
  const token = ++state.token;
  const t0 = performance.now();
  document.body.dataset.state = 'running';
  $('progress').classList.add('busy');
  $('progress').removeAttribute('value');
  const groups = caseGroups(state.cases);
  let results;
  try {
    results = await Promise.all(groups.map((g, i) => runInWorker(state.workers[i], scenarioFor(g))));
  } catch (e) {
    state.messages.run = [`The worker run failed (${e.message}); running on the main thread.`];
    state.workers = null;
    return runToEnd();
  }
  if (token !== state.token) return;
  const store = emptyStore(state.cases.length);
  const first = results[0];
  store.t = Array.from(first.t);
  store.q = first.q.map((a) => Array.from(a));
  store.y = first.y.map((a) => Array.from(a));
  const reports = [];
  state.cases.forEach((c, ci) => {
    const r = results.find((x) => x.cases.includes(c));
    const j = r.cases.indexOf(c);
    store.w[ci] = r.w[j].map((a) => Array.from(a));
    store.th[ci] = r.th[j].map((a) => Array.from(a));
    store.lyap[ci] = Array.from(r.lyap[j]);
    if (c === 1) {
      store.enorm = Array.from(r.theory[j][0]);
      store.mu1 = Array.from(r.theory[j][1]);
    }
    reports.push(r.report.cases[j]);
  });
  store.n = store.t.length;
  state.store = store;
  state.report = {
    ...first.report,
    plant_diverged: results.some((r) => r.report.plant_diverged),
    cases: reports,
  };
  const d0 = performance.now();
  drawAll();
  const draw = performance.now() - d0;
  $('clock').textContent = `t = ${state.report.time.toFixed(2)} s / ${state.scenario.horizon} s`;
  $('progress').value = 1;
  $('progress').classList.remove('busy');
  showTiming(first.steps, performance.now() - t0, Math.max(...results.map((r) => r.ms)), draw, `${results.length} workers`);
  document.body.dataset.state = 'done';
}

/** Re-runs the scenario to the horizon: on the workers if there are, else on this thread. */
function rerun() {
  return state.workers ? runParallel() : runToEnd();
}

/** Runs to the horizon in slices, keeping the page responsive; shows progress and timing. */
async function runToEnd() {
  pause();
  followPg();
  const token = ++state.token;
  const pg = state.pg;
  const t0 = performance.now();
  document.body.dataset.state = 'running';
  let compute = 0;
  $('progress').classList.add('busy');
  while (!pg.done()) {
    const s0 = performance.now();
    while (!pg.done() && performance.now() - s0 < SLICE_MS) pg.step(500);
    compute += performance.now() - s0;
    updateClock();
    await yieldToBrowser();
    if (token !== state.token) return;
  }
  const d0 = performance.now();
  pull();
  drawAll();
  const draw = performance.now() - d0;
  const wall = performance.now() - t0;
  $('progress').classList.remove('busy');
  showTiming(pg.stepsTaken(), wall, compute, draw, 'main thread');
  document.body.dataset.state = 'done';
}

function pause() {
  state.playing = false;
  $('btn-play').textContent = '▶ Play';
  $('btn-play').setAttribute('aria-pressed', 'false');
}

function play() {
  if (state.report) {
    followPg();
    state.pg.reset();
  }
  if (state.pg.done()) resetRun();
  state.playing = true;
  state.token++;
  $('btn-play').textContent = '⏸ Pause';
  $('btn-play').setAttribute('aria-pressed', 'true');
  let last = null;
  let lastDraw = 0;
  const tick = (ts) => {
    if (!state.playing) return;
    if (last !== null) {
      const speed = Number($('speed').value);
      const wall = Math.min(0.1, (ts - last) / 1000);
      const steps = Math.max(1, Math.round((speed * wall) / state.scenario.dt));
      state.pg.step(steps);
    }
    last = ts;
    if (ts - lastDraw > DRAW_MS || state.pg.done()) {
      pull();
      drawAll();
      lastDraw = ts;
    } else {
      updateClock();
    }
    if (state.pg.done()) {
      pause();
      return;
    }
    requestAnimationFrame(tick);
  };
  requestAnimationFrame(tick);
}

function resetRun() {
  state.report = null;
  state.token++;
  state.pg.reset();
  state.store = emptyStore(state.cases.length);
  pull();
  drawAll();
}

// ---------------------------------------------------------------- scenarios

function paperLike(s) {
  const a = structuredClone(s);
  for (const k of ['physics', 'admittance', 'nested']) a.cases[k].enabled = true;
  return JSON.stringify(a) === JSON.stringify(preset('paper'));
}

function matchingPreset(s) {
  const j = JSON.stringify(s);
  return PRESETS.find((p) => JSON.stringify(preset(p.id)) === j)?.id ?? null;
}

/**
 * Validates `candidate` with the core; on success makes it the scenario, updates URL and
 * controls, and re-runs. On failure keeps the current run and shows the error at its field.
 */
function applyScenario(candidate, { rerender = true, fromUrl = false } = {}) {
  let s;
  try {
    s = normalizeScenario(candidate);
  } catch (e) {
    const msg = String(e?.message ?? e);
    if (fromUrl) return msg;
    state.messages.config = msg;
    renderMessages();
    markInvalid($('controls'), fieldOf(msg));
    return msg;
  }
  state.messages.config = null;
  state.scenario = s;
  state.isPaper = paperLike(s);
  const hash = '#' + encodeScenario(s);
  if (location.hash !== hash) history.replaceState(null, '', location.pathname + location.search + hash);
  $('open-full').href = location.pathname + hash;
  if (rerender) renderControls($('controls'), s, onControlChange);
  markInvalid($('controls'), null);
  for (const b of document.querySelectorAll('#preset-buttons button')) {
    b.setAttribute('aria-pressed', String(b.dataset.preset === matchingPreset(s)));
  }
  const pg = new Playground(s);
  state.pg?.free();
  state.pg = pg;
  const cases = Array.from(pg.caseNumbers());
  state.scenarioTheta = pg.report().cases[0]?.theta_true ?? state.paper.theta_true;
  const rebuild = !state.plots || cases.join() !== state.cases.join();
  state.cases = cases;
  state.store = emptyStore(cases.length);
  state.report = null;
  // Rebuilding 17 charts costs a layout and paint of ≈ 0.1 s: only when the case set changes.
  if (rebuild) buildPlots();
  renderMessages();
  rerun();
  return null;
}

function onControlChange(next, { structural, error } = {}) {
  if (error) {
    state.messages.config = error;
    renderMessages();
    return;
  }
  applyScenario(next, { rerender: structural });
}

// ---------------------------------------------------------------- seed sweep

let sweepWorker = null;

function stopSweep(status) {
  sweepWorker?.terminate();
  sweepWorker = null;
  $('btn-sweep').disabled = false;
  $('btn-sweep-stop').disabled = true;
  if (status) $('sweep-status').textContent = status;
}

function startSweep() {
  stopSweep();
  const n = Math.round(Number($('sweep-n').value));
  const first = Math.round(Number($('sweep-first').value));
  if (!Number.isFinite(n) || n < 2 || n > 50 || !Number.isFinite(first) || first < 0 || first + n > 2 ** 53) {
    $('sweep-status').textContent = 'Seeds must be an integer in [2, 50], the first seed an integer ≥ 0.';
    return;
  }
  const seeds = Array.from({ length: n }, (_, i) => first + i);
  const reports = [];
  const t0 = performance.now();
  sweepWorker = new Worker(new URL('./sweep-worker.js', import.meta.url), { type: 'module' });
  $('btn-sweep').disabled = true;
  $('btn-sweep-stop').disabled = false;
  $('sweep-progress').value = 0;
  $('sweep-status').textContent = `running ${n} seeds…`;
  renderSweep($('sweep-table'), []);
  sweepWorker.onmessage = ({ data }) => {
    if (data.type === 'seed') {
      reports.push({ seed: data.seed, report: data.report });
      $('sweep-progress').value = reports.length / n;
      $('sweep-status').textContent = `${reports.length}/${n} seeds`;
      renderSweep($('sweep-table'), reports);
    } else if (data.type === 'done') {
      stopSweep(`${n} seeds in ${((performance.now() - t0) / 1000).toFixed(1)} s`);
      document.body.dataset.sweep = 'done';
    } else if (data.type === 'error') {
      stopSweep(`sweep failed: ${data.message}`);
    }
  };
  sweepWorker.onerror = (e) => stopSweep(`sweep failed: ${e.message}`);
  sweepWorker.postMessage({ scenario: state.scenario, seeds });
}

// ---------------------------------------------------------------- downloads

function download(name, type, text) {
  const a = document.createElement('a');
  a.href = URL.createObjectURL(new Blob([text], { type }));
  a.download = name;
  document.body.appendChild(a);
  a.click();
  setTimeout(() => { URL.revokeObjectURL(a.href); a.remove(); }, 0);
}

// ---------------------------------------------------------------- start

/** Two module workers sharing the compiled module, unless `?workers=0` or unsupported. */
function startWorkers(module) {
  if (new URL(location.href).searchParams.get('workers') === '0') return null;
  try {
    const ws = [0, 1].map(() => new Worker(new URL('./run-worker.js', import.meta.url), { type: 'module' }));
    for (const w of ws) w.postMessage({ type: 'init', module });
    return ws;
  } catch {
    return null;
  }
}

async function main() {
  let module;
  try {
    module = await WebAssembly.compileStreaming(fetch(new URL('./pkg/cloe_drone_bg.wasm', import.meta.url)));
    await init({ module_or_path: module });
  } catch (e) {
    state.messages.url = [`The WebAssembly core failed to load (${e?.message ?? e}). Build it with scripts/build-web.sh.`];
    renderMessages();
    return;
  }
  state.paper = paperTables();
  state.workers = startWorkers(module);
  const view = readUrl(location.href);
  state.view = { embed: view.embed, plots: view.plots };
  state.messages.url = view.errors;
  if (view.embed) document.body.classList.add('embed');
  for (const sec of document.querySelectorAll('[data-plot]')) sec.hidden = !visible(sec.dataset.plot);

  for (const p of PRESETS) {
    const b = document.createElement('button');
    b.type = 'button';
    b.dataset.preset = p.id;
    b.textContent = p.label;
    b.setAttribute('aria-pressed', 'false');
    b.addEventListener('click', () => applyScenario(preset(p.id)));
    $('preset-buttons').appendChild(b);
  }
  $('btn-play').addEventListener('click', () => (state.playing ? pause() : play()));
  $('btn-step').addEventListener('click', () => {
    pause();
    state.token++;
    if (state.report) {
      followPg();
      state.pg.reset();
    }
    state.pg.step(Math.max(1, Math.round(0.1 / state.scenario.dt)));
    pull();
    drawAll();
  });
  $('btn-reset').addEventListener('click', () => { pause(); resetRun(); });
  $('btn-sweep').addEventListener('click', startSweep);
  $('btn-sweep-stop').addEventListener('click', () => stopSweep('stopped'));
  $('btn-end').addEventListener('click', () => (state.pg.stepsTaken() === 0 ? rerun() : runToEnd()));
  // Exports need the full run in this thread: after a worker run, finish it here first.
  const finished = () => {
    if (state.report && !state.pg.done()) state.pg.runToEnd();
    return state.pg;
  };
  $('btn-csv').addEventListener('click', () => download('cloe-run.csv', 'text/csv', finished().csv()));
  $('btn-json').addEventListener('click', () =>
    download('cloe-run.json', 'application/json', JSON.stringify({ scenario: finished().scenario(), report: finished().report() }, null, 2)));
  $('btn-share').addEventListener('click', async () => {
    try {
      await navigator.clipboard.writeText(location.href);
      $('btn-share').textContent = 'Link copied';
    } catch {
      state.messages.run = [`Copy this link: ${location.href}`];
      renderMessages();
    }
    setTimeout(() => { $('btn-share').textContent = 'Copy link'; }, 1500);
  });
  document.addEventListener('keydown', (e) => {
    if (e.key !== ' ' || e.target.closest('input, select, textarea, button, a, canvas')) return;
    e.preventDefault();
    state.playing ? pause() : play();
  });
  let resizeTimer = 0;
  window.addEventListener('resize', () => {
    clearTimeout(resizeTimer);
    resizeTimer = setTimeout(() => { resizeAll(); drawAll(); }, 120);
  });

  let start = view.scenario ?? preset('paper');
  if (view.scenario) {
    const err = applyScenario(view.scenario, { fromUrl: true });
    if (err === null) return;
    state.messages.url.push(`The link's scenario is invalid: ${err}. Showing the defaults.`);
    start = preset('paper');
  }
  applyScenario(start);
}

main();
