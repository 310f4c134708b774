// Draws everything from the state (state.js): the charts, the 3-D path, the tables, the
// messages, the clock and the timing read-out. No simulation here.
import { TimePlot, COLORS, TRUTH_DASH, BOUND } from './plots.js';
import { Path3D } from './path3d.js';
import { renderTables, renderBoundNote } from './tables.js';
import { padded, caseStyles, caseDashes, forecastAt } from './state.js';
import { yieldToEventLoop } from './util.js';

const $ = (id) => document.getElementById(id);

/** Whether panel `name` is on display: asked for by the URL and not behind another tab. */
const visible = (state, name) => state.view.plots.includes(name) && !document.querySelector(`[data-plot="${name}"]`)?.hidden;

/** Infos of the enabled cases, in order. */
const enabled = (state) => state.cases.map((n) => state.infos.find((i) => i.number === n));

/** Shows the URL, edit and run messages (text only, never markup). */
export function renderMessages(state) {
  const box = $('messages');
  box.replaceChildren();
  const add = (kind, text) => {
    const p = document.createElement('p');
    p.className = `msg ${kind}`;
    p.textContent = text;
    box.appendChild(p);
  };
  for (const m of state.messages.url) add('error', m);
  if (state.messages.core) add('error', state.messages.core);
  if (state.messages.config) add('error', `Scenario JSON: ${state.messages.config}`);
  for (const [path, m] of Object.entries(state.messages.fields)) add('error', `${m} (scenario field ${path})`);
  for (const m of state.messages.run) add('warn', m);
}

/** Shows `text` as the page's message about the core or a download (`state.messages.core`). */
export function showMessage(state, text) {
  state.messages.core = text;
  renderMessages(state);
}

/** The "stale" marker over the plots and tables (`state.stale`: why, or null). */
export function showStale(state) {
  const note = $('stale-note');
  note.hidden = !state.stale;
  note.textContent = state.stale ? `Stale — ${state.stale}` : '';
  document.body.classList.toggle('stale', !!state.stale);
}

/** A run stopped by the user at simulated time `time`. */
export function showStopped(state, time) {
  $('progress').classList.remove('busy');
  $('btn-stop').disabled = true;
  $('clock').textContent = `t = ${time.toFixed(2)} s / ${state.scenario.horizon} s (stopped)`;
  $('timing').textContent = 'stopped';
  document.body.dataset.state = 'stopped';
  showStale(state);
}

/** Every chart built (see `buildPlots`). */
const allPlots = (state) => (state.plots ? [...state.plots.states, ...state.plots.theta, ...state.plots.errors, ...(state.plots.forecast ? [state.plots.forecast] : [])] : []);

function destroyPlots(state) {
  if (!state.plots) return;
  for (const p of allPlots(state)) p.destroy();
  for (const id of ['states-grid', 'theta-grid', 'errors-grid', 'forecast-grid']) $(id).replaceChildren();
}

/** (Re)builds every chart for the enabled cases (a layout and paint of ≈ 0.1 s). */
export function buildPlots(state) {
  destroyPlots(state);
  const styles = caseStyles(state.infos);
  const dashes = caseDashes(state.infos);
  const infos = enabled(state);
  const { theta, coords } = state.labels;
  const compact = state.view.embed;
  // Only the panels the URL asks for get their charts (an embed builds one or two groups).
  const wanted = (name) => state.view.plots.includes(name);
  const caseSeries = infos.map((i) => ({ label: styles[i.number].label, color: styles[i.number].color, width: 1.6, dash: dashes[i.number] }));
  // The truth is drawn last (on top of the cases), dashed.
  const truth = { label: 'true', color: COLORS.truth, width: 1.6, dash: TRUTH_DASH };
  const states = !wanted('states') ? [] : coords.map((c) => new TimePlot($('states-grid'), {
    title: `${c.name} (${c.unit})`,
    unit: `${c.name} (${c.unit})`,
    sync: 'states',
    compact,
    series: [{ label: 'meas', color: COLORS.measured, width: 1 }, ...caseSeries, truth],
  }));
  const thetas = !wanted('theta') ? [] : theta.map((th) => new TimePlot($('theta-grid'), {
    title: `${th.symbol} = ${th.name}`,
    unit: th.symbol,
    height: 170,
    sync: 'theta',
    compact,
    series: [...caseSeries, truth],
  }));
  // Theorem 1's bound, for each case that records ‖E‖ and μ1.
  const bounds = !wanted('errors') ? [] : infos.filter((i) => i.theory.includes('E_norm') && i.theory.includes('mu1'));
  const errors = !wanted('errors') ? [] : errorPlots({ infos, bounds, caseSeries, styles, dashes, compact });
  const forecast = !wanted('forecast') ? null : forecastPlot({ infos, styles, dashes, compact });
  state.path ??= new Path3D($('path3d'));
  state.plots = { states, theta: thetas, errors, forecast, bounds: bounds.map((i) => i.number) };
  state.view.hidden = state.view.hidden.filter((n) => state.cases.includes(n));
  renderKey(state);
  applyHidden(state);
  resizeAll(state);
}

/** What each case's "lyapunov" series is, by case key; a Kalman filter's (its NEES) by its theory names. */
const LYAPUNOV = { physics: 'V (eq. 9)', admittance: 'W (eq. 23)', nested: 'W (eq. 23)' };

/** The Lyapunov panel's title naming only the functions of the cases `infos` that run. */
function lyapunovTitle(infos, styles) {
  const what = (i) => LYAPUNOV[i.key] ?? (i.theory.includes('nees_motion') ? 'x̃ᵀP⁻¹x̃ (NEES)' : 'its Lyapunov function');
  const groups = new Map();
  for (const i of infos) groups.set(what(i), [...(groups.get(what(i)) ?? []), styles[i.number].label]);
  return `Lyapunov functions: ${[...groups].map(([f, labels]) => `${f} of ${labels.join(', ')}`).join('; ')}`;
}

/** The inference errors, Theorem 1's bound per case of `bounds`, and the Lyapunov functions. */
function errorPlots({ infos, bounds, caseSeries, styles, dashes, compact }) {
  const errors = [['position', 'm'], ['attitude', 'rad']].map(([what, unit]) => new TimePlot($('errors-grid'), {
    title: `‖w − q‖ ${what} (${unit})`, unit, sync: 'errors', series: caseSeries, compact,
  }));
  for (const i of bounds) {
    errors.push(new TimePlot($('errors-grid'), {
      title: `Theorem 1 (the paper): ‖E‖ of ${i.label} against its practical bound μ1`,
      short: `‖E‖ of ${i.label} and its bound μ1 (log)`,
      unit: '‖E‖, μ1 (log scale)',
      sync: 'errors',
      log: true,
      compact,
      series: [
        { label: '‖E‖', color: styles[i.number].color, width: 1.6, dash: dashes[i.number] },
        { label: 'μ1', color: BOUND.color, width: 1.4, dash: BOUND.dash },
      ],
    }));
  }
  errors.push(new TimePlot($('errors-grid'), {
    title: lyapunovTitle(infos, styles),
    short: 'V, W or NEES (log)',
    unit: 'V or W (log scale)',
    sync: 'errors',
    log: true,
    compact,
    series: caseSeries,
  }));
  return errors;
}

/**
 * Forecast error against horizon (scenario `forecast`): per case its forecast (solid, with
 * points) and its true-Θ anchor (thin, dashed, the same colour); the constant-velocity
 * extrapolation of the measurements is the same for every case (grey).
 */
function forecastPlot({ infos, styles, dashes, compact }) {
  return new TimePlot($('forecast-grid'), {
    title: 'RMS position error ‖p̂ − p‖ of the forecasts (m, log scale) against the horizon',
    short: 'RMS ‖p̂ − p‖ (m, log) against the horizon (s)',
    unit: 'RMS ‖p̂ − p‖ (m)',
    log: true,
    compact,
    height: 300,
    x: { name: 'horizon', label: 'horizon (s)' },
    series: [
      ...infos.flatMap((i) => [
        { label: `${styles[i.number].label} forecast`, color: styles[i.number].color, width: 2, dash: dashes[i.number], points: true },
        { label: `${styles[i.number].label} true Θ`, color: styles[i.number].color, width: 1, dash: [3, 3], points: true },
      ]),
      { label: 'constant velocity', color: 'rgb(120,130,140)', width: 1.6, dash: [8, 3, 2, 3], points: true },
    ],
  });
}

/** A line swatch in `color` with the dash pattern `dash` (as a CSS gradient). */
function swatch(color, dash = []) {
  const i = document.createElement('i');
  if (!dash.length) {
    i.style.background = color;
    return i;
  }
  let x = 0;
  const stops = [];
  dash.forEach((d, k) => {
    const c = k % 2 ? 'transparent' : color;
    stops.push(`${c} ${x}px`, `${c} ${x + d}px`);
    x += d;
  });
  i.style.background = `repeating-linear-gradient(90deg, ${stops.join(', ')})`;
  return i;
}

/** What each panel draws besides the cases, for the key (`renderKey`). */
const KEY_ITEMS = {
  path: ['truth', 'measured'],
  states: ['truth', 'measured', 'time'],
  theta: ['truth', 'time'],
  errors: ['bound', 'time'],
  forecast: ['forecast'],
};

/** The key's line for item `what` (see `KEY_ITEMS`). */
function keyItem(what) {
  const s = document.createElement('span');
  s.className = 'key-item';
  s.dataset.key = what;
  if (what === 'truth') s.append(swatch(COLORS.truth, TRUTH_DASH), 'true (dashed, on top)');
  else if (what === 'measured') s.append(swatch('rgb(120,130,140)'), 'measured (meas)');
  else if (what === 'bound') s.append(swatch(BOUND.color, BOUND.dash), 'μ1: Theorem 1’s bound (dotted)');
  else if (what === 'time') s.append('time axes: t in s');
  else if (what === 'ghost') s.append(swatch('rgba(120,130,140,0.7)', [6, 4]), 'translucent: a case’s latest forecast');
  else s.append('per case: thick with dots, its forecast; thin dashed, with the true Θ; grey dash-dot, constant velocity');
  return s;
}

/**
 * The key of the plots on display: what they draw besides the cases (the truth, the
 * measurements, μ1, the forecasts' anchors), and one toggle per case that shows or hides it
 * in every plot and the 3-D path at once. Hidden when no panel on display draws the cases.
 */
export function renderKey(state) {
  const styles = caseStyles(state.infos);
  const dashes = caseDashes(state.infos);
  const box = $('key');
  const shown = Object.keys(KEY_ITEMS).filter((p) => visible(state, p));
  // The 3-D path's forecast ghosts: named in an embed's key (the full page has a note under the path).
  const ghosts = state.view.embed && state.scenario?.forecast?.enabled && shown.includes('path');
  box.hidden = shown.length === 0;
  box.replaceChildren();
  const items = new Set(shown.flatMap((p) => KEY_ITEMS[p]));
  // The time-axes note and the forecasts' series only where the plots have neither axis
  // labels nor legends (embeds).
  if (!state.view.embed) {
    items.delete('time');
    items.delete('forecast');
  }
  if (ghosts) items.add('ghost');
  for (const what of ['truth', 'measured', 'bound', 'forecast', 'ghost', 'time']) if (items.has(what)) box.append(keyItem(what));
  for (const n of state.cases) {
    const b = document.createElement('button');
    b.type = 'button';
    b.className = 'case-toggle';
    b.dataset.case = String(n);
    b.title = `Show or hide ${styles[n].name} in every plot`;
    b.setAttribute('aria-pressed', String(!state.view.hidden.includes(n)));
    b.append(swatch(styles[n].color, dashes[n]), `${styles[n].label} ${state.infos.find((i) => i.number === n)?.name ?? ''}`);
    b.addEventListener('click', () => {
      const h = state.view.hidden;
      state.view.hidden = h.includes(n) ? h.filter((x) => x !== n) : [...h, n];
      b.setAttribute('aria-pressed', String(!state.view.hidden.includes(n)));
      applyHidden(state);
      drawPath(state);
    });
    box.appendChild(b);
  }
}

/** Shows or hides each case's series in every chart (`state.view.hidden`: case numbers). */
function applyHidden(state) {
  const { plots } = state;
  if (!plots) return;
  state.cases.forEach((n, c) => {
    const on = !state.view.hidden.includes(n);
    for (const p of plots.states) p.show(2 + c, on);
    for (const p of plots.theta) p.show(1 + c, on);
    for (const p of plots.errors.slice(0, 2)) p.show(1 + c, on);
    plots.errors[plots.errors.length - 1]?.show(1 + c, on);
    plots.forecast?.show(1 + 2 * c, on);
    plots.forecast?.show(2 + 2 * c, on);
    const b = plots.bounds.indexOf(n);
    if (b >= 0) plots.errors[2 + b].wrap.hidden = !on;
  });
}

/**
 * Makes the charts not made yet, one per task (a chart costs ≈ 10 ms), the panel on display
 * first; an embed calls it while its run computes.
 */
export async function makeCharts(state) {
  const plots = allPlots(state).sort((a, b) => (b.wrap.offsetParent !== null) - (a.wrap.offsetParent !== null));
  for (const p of plots) {
    if (state.plots === null || !allPlots(state).includes(p)) return;
    p.ready();
    await yieldToEventLoop();
  }
}

/** Fits every chart to its box. */
export function resizeAll(state) {
  if (!state.plots) return;
  for (const p of allPlots(state)) p.resize();
  state.path?.resize();
}

/** Inference error ‖w − q_true‖ over coordinates lo…lo+2, per case, as long as t. */
function errorNorms(store, lo) {
  return store.w.map((w) => {
    const out = new Array(store.n).fill(null);
    const m = w[0].length;
    for (let j = 0; j < m; j++) {
      let s = 0;
      for (let i = lo; i < lo + 3; i++) {
        const d = w[i][j] - store.q[i][j];
        s += d * d;
      }
      out[j] = Math.sqrt(s);
    }
    return out;
  });
}

/** Draws the store and the report of `state` into every visible view. */
export function drawAll(state) {
  for (const job of drawJobs(state)) job();
}

/**
 * As `drawAll`, one chart per task: an embed's first drawing of its run, which may share its
 * page's thread (a same-site frame) and must not hold it long.
 */
export async function drawSliced(state) {
  for (const job of drawJobs(state)) {
    job();
    await yieldToEventLoop();
  }
}

/**
 * Per enabled case, the time it diverged (the run's report), once the display has reached it
 * (a run drawn as it progresses, or an embed's playhead, may be before it), else null.
 */
function stoppedAt(state) {
  const { store } = state;
  const now = store.n ? store.t[store.n - 1] : -Infinity;
  return state.cases.map((num) => {
    const r = state.report?.cases.find((x) => x.case === num);
    return r?.diverged && r.divergence.time <= now + 1e-9 ? r.divergence.time : null;
  });
}

/** What `drawAll` does, as one function per chart (and one for the rest). */
function drawJobs(state) {
  const { store, plots } = state;
  if (!plots || !store) return [];
  const n = store.n;
  const t = store.t;
  const ncases = state.cases.length;
  const cols = (f) => Array.from({ length: ncases }, (_, c) => f(c));
  const at = stoppedAt(state);
  const jobs = [];
  if (visible(state, 'states')) {
    plots.states.forEach((p, i) => jobs.push(() => p.setData(t, [store.y[i], ...cols((c) => padded(store.w[c][i], n)), store.q[i]], [null, ...at, null])));
  }
  if (visible(state, 'theta')) {
    // The truth: Θ(t) when the drone's parameters change (plant.events), else the constant.
    const truth = (k) => (store.thetaTrue?.[k]?.length ? padded(store.thetaTrue[k], n) : new Array(n).fill(state.theta[k]));
    plots.theta.forEach((p, k) => jobs.push(() => p.setData(t, [...cols((c) => padded(store.thetaHat[c][k], n)), truth(k)], [...at, null])));
  }
  if (visible(state, 'errors')) {
    jobs.push(() => plots.errors[0].setData(t, errorNorms(store, 0), at), () => plots.errors[1].setData(t, errorNorms(store, 3), at));
    const positive = (a) => padded(Array.prototype.map.call(a, (v) => (v > 0 ? v : null)), n);
    plots.bounds.forEach((num, b) => jobs.push(() => {
      const c = state.cases.indexOf(num);
      plots.errors[2 + b].setData(t, [positive(store.theory[c].E_norm), positive(store.theory[c].mu1)], [at[c], null]);
    }));
    jobs.push(() => plots.errors[2 + plots.bounds.length].setData(t, cols((c) => positive(store.theory[c].lyapunov)), at));
  }
  if (visible(state, 'forecast')) jobs.push(() => drawForecast(state));
  jobs.push(() => drawPath(state), () => drawReport(state));
  return jobs;
}

/** The tables, the note beside their title and the run's messages (divergence). */
function drawReport(state) {
  const report = state.report;
  if (report) {
    if (visible(state, 'tables')) {
      renderTables($('tables'), report, state);
      renderBoundNote($('bound-status'), report, state.bound);
    }
    $('tables-note').textContent = state.isPaper ? '; the paper’s values in brackets' : ' (no paper values: this is not the paper’s scenario)';
    const styles = caseStyles(state.infos);
    state.messages.run = report.cases
      .filter((c) => c.diverged)
      .map((c) => `${styles[c.case].name} diverged at t = ${c.divergence.time.toFixed(3)} s and was stopped: ${c.divergence.reason}. Its curves end there.`);
    if (report.plant_diverged) state.messages.run.push('The simulated drone itself diverged; the run was stopped.');
  }
  renderMessages(state);
}

/**
 * The forecast error against horizon from the report's per-case `forecast` (RMS position
 * error of the forecast, of the true-Θ anchor and of the constant-velocity anchor per
 * horizon); the chart is hidden and a note says why when the run has no forecasts.
 */
function drawForecast(state) {
  const p = state.plots.forecast;
  const cases = state.report?.cases ?? [];
  const fc = cases.filter((c) => c.forecast);
  const note = $('forecast-note');
  const scored = fc.some((c) => c.forecast.some((h) => h.forecasts > 0));
  p.wrap.hidden = !scored;
  if (!scored) {
    note.textContent = !state.report ? '' : fc.length
      ? 'No forecast has come due yet (run further: a forecast is scored when the run reaches its horizon).'
      : 'This run makes no forecasts: turn them on under “Forecasts” in the controls (or set forecast.enabled in the scenario JSON).';
    p.setData([], state.cases.flatMap(() => [[], []]).concat([[]]));
    return;
  }
  note.textContent = `Forecasts every ${state.scenario.forecast?.every ?? '–'} s from t = ${state.scenario.forecast?.start ?? '–'} s, each scored against the drone’s true position when the run reaches its time. Per case (its colour): thick with dots, its forecast; thin dashed, the same inferred state rolled forward with the true Θ; grey dash-dot, the constant-velocity extrapolation of the measurements.`;
  const hs = fc[0].forecast.map((h) => h.horizon_s);
  const pos = (v) => (v != null && v > 0 ? v : null);
  const byCase = (n) => cases.find((c) => c.case === n)?.forecast ?? [];
  const arrays = state.cases.flatMap((n) => {
    const f = byCase(n);
    return [hs.map((_, j) => pos(f[j]?.rms_position_m)), hs.map((_, j) => pos(f[j]?.rms_position_true_theta_m))];
  });
  arrays.push(hs.map((_, j) => pos(fc[0].forecast[j].rms_position_constant_velocity_m)));
  p.setData(hs, arrays);
}

/** Updates the line under the tables (the bound's progress). */
export function drawBoundNote(state) {
  if (state.report && visible(state, 'tables')) renderBoundNote($('bound-status'), state.report, state.bound);
}

/** Redraws only the tables (after the Cramér–Rao bound arrives or is cancelled). */
export function drawTables(state) {
  if (!state.report || !visible(state, 'tables')) return;
  renderTables($('tables'), state.report, state);
  renderBoundNote($('bound-status'), state.report, state.bound);
}

/**
 * The 3-D path: measurements, the shown cases, the truth on top (the box from truth and
 * measurements); with forecasts, each shown case's latest forecast issued at or before the
 * playhead (the store's last time) as a ghost curve ahead of it: translucent, dashed, its end
 * marked by a ring.
 */
function drawPath(state) {
  const { store } = state;
  if (!visible(state, 'path') || !store || !state.path) return;
  const styles = caseStyles(state.infos);
  const dashes = caseDashes(state.infos);
  const now = store.n ? store.t[store.n - 1] : -Infinity;
  const ghosts = state.cases.flatMap((num, c) => {
    const f = state.view.hidden.includes(num) ? null : forecastAt(store.forecastPaths?.[c], now);
    return f ? [{ label: `${styles[num].name} forecast from t = ${f.t} s`, color: `${styles[num].color}b3`, dash: [6, 4], xs: f.xs, ys: f.ys, zs: f.zs, width: 2.2, marker: 'ring', issued: f.t }] : [];
  });
  state.ghosts = ghosts.map((g) => g.label);
  const h = state.scenario?.forecast?.horizons;
  $('path-note').textContent = ghosts.length
    ? `Ghost curves (translucent, dashed, a ring at the end): each shown case’s latest forecast, issued at t = ${ghosts[0].issued} s, ${h ? h[h.length - 1] : '?'} s ahead along its model.`
    : '';
  state.path.setData([
    { label: 'measured', color: 'rgba(120,130,140,0.35)', xs: store.y[0], ys: store.y[1], zs: store.y[2], dots: 3, box: true },
    ...state.cases.flatMap((num, c) => (state.view.hidden.includes(num) ? [] : [{ label: styles[num].name, color: styles[num].color, dash: dashes[num], xs: store.w[c][0], ys: store.w[c][1], zs: store.w[c][2], width: 1.4 }])),
    ...ghosts,
    { label: 'true', color: COLORS.truth, dash: TRUTH_DASH, xs: store.q[0], ys: store.q[1], zs: store.q[2], width: 1.8, box: true, ends: true },
  ]);
}

/**
 * The clock and the progress bar: of the worker run in progress (`live` = `{ progress,
 * time }`), else of the finished worker run, else of the main-thread Playground.
 */
export function updateClock(state, live) {
  const fromWorkers = state.source === 'workers' && state.report;
  // An embed has no Playground on the page's thread (runner.js `load`).
  const time = live ? live.time : fromWorkers ? state.report.time : state.pg?.time() ?? 0;
  $('clock').textContent = `t = ${time.toFixed(2)} s / ${state.scenario.horizon} s`;
  $('progress').value = live ? live.progress : fromWorkers ? 1 : state.pg?.progress() ?? 0;
}

/** Marks the page busy: a run to the horizon has started (from t = 0 on the workers). */
export function showBusy(state, mainThread) {
  document.body.dataset.state = 'running';
  $('progress').classList.add('busy');
  $('btn-stop').disabled = false;
  $('timing').textContent = `running ${state.cases.length} case${state.cases.length > 1 ? 's' : ''} × ${state.scenario.horizon} s…`;
  if (!mainThread) updateClock(state, { progress: 0, time: 0 });
}

/** Marks the run done and shows its timing (also as data-* attributes of #timing). */
export function showDone(state, { wall, compute, draw, steps, mode, rerun, drone }) {
  $('progress').classList.remove('busy');
  $('btn-stop').disabled = true;
  const el = $('timing');
  const all = state.cases.length;
  const which = rerun.length === all ? `${all} case${all > 1 ? 's' : ''}` : `${rerun.length} of ${all} cases (${rerun.map((n) => state.infos.find((i) => i.number === n)?.label ?? n).join(', ')})`;
  // Nothing re-ran (e.g. a case turned off): every result kept.
  el.textContent = rerun.length === 0 ? `nothing re-ran, ${all} case${all > 1 ? 's' : ''} kept: ${wall.toFixed(0)} ms` : `${which} × ${steps.toLocaleString('en')} steps: ${wall.toFixed(0)} ms`;
  el.title = `wall time of the re-run ${wall.toFixed(1)} ms (${mode}${drone ? '' : ', drone kept'}): stepping the core ${compute.toFixed(1)} ms, drawing ${draw.toFixed(1)} ms`;
  el.dataset.drawMs = String(draw);
  el.dataset.wallMs = String(wall);
  el.dataset.computeMs = String(compute);
  el.dataset.mode = mode;
  el.dataset.rerun = rerun.join(',');
  document.body.dataset.state = 'done';
}

/** The play button's look. */
export function showPlaying(on) {
  // ▮▮ (U+25AE) renders in common fonts, unlike ⏸.
  $('btn-play').textContent = on ? '▮▮ Pause' : '▶ Play';
  $('btn-play').setAttribute('aria-pressed', String(on));
}
