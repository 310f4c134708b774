// cloe-drone playground: wiring only. The core (core.js), the state (state.js), running
// (runner.js), the views (views.js, controls.js, tables.js, sweep.js) and the URL (url.js).
import * as core from './core.js';
import { createState, digestStore, presetButtons } from './state.js';
import { Runner } from './runner.js';
import { readUrl, readPreset, encodeScenario, overlay, carries, PLOTS } from './url.js';
import { linkFor, setupEmbed } from './share.js';
import { renderControls, showFieldErrors, syncEditor, setPath } from './controls.js';
import { setupSweep } from './sweep.js';
import { setupFamily } from './family.js';
import { BoundSlot } from './bound.js';
import * as views from './views.js';
import { renderExplain, presetSentence } from './explain.js';

const $ = (id) => document.getElementById(id);
/** Content-Security-Policy violations seen by this page (for the end-to-end test). */
const cspViolations = [];
document.addEventListener('securitypolicyviolation', (e) => cspViolations.push(`${e.violatedDirective}: ${e.blockedURI}`));
const state = createState();
state.view.plots = PLOTS.slice();
const bound = new BoundSlot(state, () => views.drawTables(state), () => views.drawBoundNote(state));

/** The last run to the horizon: `{ report, scenario }` (the scenario that report is of). */
let lastRun = null;

/**
 * Table II's bound follows the report on display: computed (in a worker) for a run at its
 * horizon, cancelled for a partial one (play, step, stop). A worker run's report is that of
 * the scenario it finished with (after a Stop the previous run stays on display, stale); the
 * main-thread Playground's is that of the current scenario.
 */
function syncBound() {
  const r = state.report;
  if (!r || !r.done) {
    if (state.bound || bound.busy) bound.cancel();
    return;
  }
  // Nothing shows the bound (an embed without the tables): not computed.
  if (state.bound?.report === r || !state.view.plots.includes('tables')) return;
  const scenario = lastRun?.report === r ? lastRun.scenario : state.source === 'pg' ? state.scenario : null;
  if (scenario) bound.request(scenario, r);
}

const runner = new Runner(core, state, {
  started: (mainThread) => {
    bound.cancel();
    views.showBusy(state, mainThread);
  },
  progress: (live) => views.updateClock(state, live),
  frame: () => {
    views.drawAll(state);
    views.updateClock(state);
    syncBound();
  },
  playing: (on) => views.showPlaying(on),
  failed: (message, error) => {
    if (error && isTrap(error)) {
      recover(error);
      return;
    }
    state.messages.core = message;
    views.renderMessages(state);
  },
  stopped: (time) => {
    state.stale = `Stopped at t = ${time.toFixed(2)} s of ${state.scenario.horizon} s: the plots and tables do not show the controls' scenario to its horizon. Run to end runs it.`;
    views.showStopped(state, time);
  },
  finished: (timing) => {
    const d0 = performance.now();
    views.drawAll(state);
    const draw = performance.now() - d0;
    views.updateClock(state);
    state.timing = { ...timing, draw, wall: performance.now() - timing.t0 };
    views.showDone(state, state.timing);
    state.lastGood = state.scenario;
    lastRun = { report: state.report, scenario: state.scenario };
    traps = 0;
    refreshStale();
    syncBound();
  },
});

/** Whether `s` is the paper's scenario, whichever of the paper's cases are enabled. */
function paperLike(s) {
  const paper = core.preset('paper');
  const a = structuredClone(s);
  for (const i of state.infos) if (i.paper && a.cases[i.key]) a.cases[i.key].enabled = paper.cases[i.key].enabled;
  return JSON.stringify(a) === JSON.stringify(paper);
}

function matchingPreset(s) {
  const j = JSON.stringify(s);
  return state.presets.find((p) => p.json === j)?.id ?? null;
}

/** Whether `e` is a trap of the WebAssembly module (its instance may be unusable). */
function isTrap(e) {
  return e instanceof WebAssembly.RuntimeError || /RuntimeError|unreachable|out of memory|memory access out of bounds/i.test(String(e?.message ?? e));
}

let traps = 0;

/**
 * After a trap of the core: a message, fresh workers, and back to the last scenario that
 * ran to the end (or the defaults), so the page stays usable.
 */
function recover(e) {
  const text = String(e?.message ?? e).split('\n')[0];
  traps++;
  state.messages.core = `The WebAssembly core stopped with an internal error (${text}) on this scenario; the page went back to the last valid run. Please report the link if it is reproducible.`;
  if (traps > 5) {
    // Even the defaults trap: stop trying, say so.
    state.messages.core += ' The core keeps failing: reload the page.';
    views.renderMessages(state);
    return;
  }
  // The trapped Playground may hold a borrow: drop it rather than call into it again.
  state.pg = null;
  runner.respawnWorkers();
  const back = traps < 3 && state.lastGood ? state.lastGood : core.preset('paper');
  state.lastGood = null;
  applyScenario(back, { keepCoreMessage: true });
  views.renderMessages(state);
}

/** The "stale" marker: shown while a control holds a value not applied, or a run was stopped. */
function refreshStale() {
  const invalid = Object.keys(state.messages.fields).length > 0 || state.messages.config !== null;
  if (invalid) state.stale = 'The controls hold a value that is not valid (marked in red): the plots and tables show the last valid run.';
  else if (document.body.dataset.state !== 'stopped') state.stale = null;
  views.showStale(state);
}

/**
 * The control's message: its label, then the core's text without the field's JSON path —
 * kept when the core names another field than the control's (e.g. a list's item, or the
 * relation between two fields).
 */
function fieldMessage(label, message, same = true) {
  return `${label}: ${same ? message.replace(/^invalid scenario field `[^`]*`: /, '') : message}`;
}

/**
 * The allowed values of the control at `path`, in the core's words: the core's message for
 * a value no field accepts (1e300, then 2⁶⁰ for integers), without the value.
 */
function allowedRange(path) {
  for (const probe of [1e300, 2 ** 60]) {
    const s = structuredClone(state.scenario);
    setPath(s, path, probe);
    try {
      core.normalizeScenario(s);
    } catch (e) {
      const err = core.coreError(e);
      const m = /(must be [^]*?), got /.exec(err.message);
      if (err.field === path && m) return m[1];
    }
  }
  return 'must be a finite number';
}

/**
 * Validates `candidate` with the core; on success makes it the scenario, updates URL and
 * controls, and re-runs (only what changed). On failure keeps the current run and shows the
 * error at its field. Returns the error message or null.
 */
function applyScenario(candidate, { rerender = true, fromUrl = false, path = null, label = null, editor = false, keepCoreMessage = false } = {}) {
  let s;
  try {
    s = core.normalizeScenario(candidate);
  } catch (e) {
    const err = core.coreError(e);
    if (fromUrl) return err.message;
    if (path) state.messages.fields[path] = fieldMessage(label ?? path, err.message, err.field === path);
    else state.messages.config = err.message;
    showFieldErrors($('controls'), state.messages.fields, path ? null : err.field);
    if (editor) $('controls').querySelector('textarea[data-path=""]')?.setAttribute('aria-invalid', 'true');
    views.renderMessages(state);
    refreshStale();
    return err.message;
  }
  if (!keepCoreMessage) state.messages.core = null;
  state.messages.config = null;
  if (path) delete state.messages.fields[path];
  // Rebuilt controls show the scenario in effect: no control holds a rejected value then.
  if (rerender) state.messages.fields = {};
  state.scenario = s;
  state.isPaper = paperLike(s);
  const hash = '#' + encodeScenario(s);
  // The hash is read over the link's ?preset=: dropped when that preset has a field the
  // scenario lacks (e.g. intent's reference.switch turned off), which reloading would restore.
  const query = new URLSearchParams(location.search);
  const named = query.get('preset');
  if (named !== null && core.presetNames().includes(named) && !carries(core.preset(named), s, s)) query.delete('preset');
  const search = query.get('preset') === named ? location.search : (query.toString() ? `?${query}` : '');
  if (location.hash !== hash || search !== location.search) history.replaceState(null, '', location.pathname + search + hash);
  $('open-full').href = location.pathname + hash;
  if (rerender) renderControls($('controls'), s, onControlChange, state);
  syncEditor($('controls'), s, { force: editor });
  showFieldErrors($('controls'), state.messages.fields);
  const match = matchingPreset(s);
  for (const b of document.querySelectorAll('#preset-buttons button')) b.setAttribute('aria-pressed', String(b.dataset.preset === match));
  const before = state.cases.join();
  try {
    runner.load();
  } catch (e) {
    if (!isTrap(e)) throw e;
    recover(e);
    return String(e?.message ?? e);
  }
  state.theta = state.pg.report().cases[0]?.theta_true ?? state.paper.theta_true;
  // Rebuilding the charts costs a layout and paint of ≈ 0.1 s: only when the case set changes.
  if (!state.plots || before !== state.cases.join()) views.buildPlots(state);
  views.renderMessages(state);
  refreshStale();
  runner.rerun();
  return null;
}

function onControlChange(next, { structural = false, error, path = null, label = null, text, message, editor = false } = {}) {
  if (error) {
    state.messages.config = error;
    $('controls').querySelector('textarea[data-path=""]')?.setAttribute('aria-invalid', 'true');
    views.renderMessages(state);
    refreshStale();
    return;
  }
  if (next === null) {
    // Not a finite number: the core's range for the field, without running anything.
    const shown = text === '' ? 'an empty field' : `“${text.length > 24 ? text.slice(0, 24) + '…' : text}”`;
    state.messages.fields[path] = message ? `${label}: ${message}.` : `${label}: ${shown} is not a finite number; ${allowedRange(path)}.`;
    showFieldErrors($('controls'), state.messages.fields);
    views.renderMessages(state);
    refreshStale();
    return;
  }
  applyScenario(next, { rerender: structural, path, label, editor });
}

function download(name, type, text) {
  const a = document.createElement('a');
  a.href = URL.createObjectURL(new Blob([text], { type }));
  a.download = name;
  document.body.appendChild(a);
  a.click();
  setTimeout(() => { URL.revokeObjectURL(a.href); a.remove(); }, 0);
}

/**
 * The whole run's CSV, computed in a Web Worker (the page stays responsive), with the
 * progress on the CSV button; on the main thread if workers are unavailable.
 */
function exportCsv(scenario) {
  const button = $('btn-csv');
  let worker;
  try {
    worker = new Worker(new URL('./export-worker.js', import.meta.url), { type: 'module' });
  } catch {
    download('cloe-run.csv', 'text/csv', runner.finished().csv());
    return;
  }
  button.disabled = true;
  button.textContent = 'CSV 0 %';
  const done = () => {
    worker.terminate();
    button.disabled = false;
    button.textContent = 'CSV';
  };
  worker.onmessage = ({ data }) => {
    if (data.progress !== undefined) {
      button.textContent = `CSV ${Math.floor(data.progress * 100)} %`;
      return;
    }
    done();
    if (data.error) {
      state.messages.core = `The CSV export failed: ${data.error}`;
      views.renderMessages(state);
    } else {
      download('cloe-run.csv', 'text/csv', data.csv);
    }
  };
  worker.onerror = (e) => {
    done();
    state.messages.core = `The CSV export failed (${e.message}).`;
    views.renderMessages(state);
  };
  worker.postMessage({ scenario });
}

function wire() {
  for (const p of state.presets) {
    const b = document.createElement('button');
    b.type = 'button';
    b.dataset.preset = p.id;
    b.textContent = p.label;
    b.title = presetSentence(p.id) ?? '';
    b.setAttribute('aria-pressed', 'false');
    b.addEventListener('click', () => applyScenario(core.preset(p.id)));
    $('preset-buttons').appendChild(b);
  }
  const speed = () => Number($('speed').value);
  const togglePlay = () => (state.playing ? runner.pause() : runner.play(speed));
  $('btn-play').addEventListener('click', togglePlay);
  $('btn-step').addEventListener('click', () => runner.step(0.1));
  $('btn-reset').addEventListener('click', () => runner.reset());
  $('btn-stop').addEventListener('click', () => runner.stop());
  $('btn-end').addEventListener('click', () => (state.pg.stepsTaken() === 0 ? runner.rerun() : runner.runToEnd()));
  // Exports need the full run in this thread: after a worker run, it is finished here first.
  $('btn-csv').addEventListener('click', () => {
    const pg = state.pg;
    // After Pause or Step the main-thread run is not at the horizon: say the file is partial.
    if (state.source === 'pg' && pg.stepsTaken() > 0 && !pg.done()) {
      state.messages.core = `The CSV holds the run up to t = ${pg.time().toFixed(2)} s of ${state.scenario.horizon} s (paused): partial. Run to end first for the whole run.`;
      views.renderMessages(state);
      download(`cloe-run-partial-${pg.time().toFixed(1)}s.csv`, 'text/csv', pg.csv());
      return;
    }
    if (pg.done()) {
      download('cloe-run.csv', 'text/csv', pg.csv());
      return;
    }
    exportCsv(state.scenario);
  });
  $('btn-json').addEventListener('click', () => {
    const pg = runner.finished();
    download('cloe-run.json', 'application/json', JSON.stringify({ scenario: pg.scenario(), report: pg.report() }, null, 2));
  });
  // The short link: the nearest preset and only the fields that differ from it.
  $('btn-share').addEventListener('click', async () => {
    const link = linkFor(state.scenario, state.presets);
    $('btn-share').dataset.link = link;
    try {
      await navigator.clipboard.writeText(link);
      $('btn-share').textContent = 'Link copied';
    } catch {
      state.messages.core = `Copy this link: ${link}`;
      views.renderMessages(state);
    }
    setTimeout(() => { $('btn-share').textContent = 'Copy link'; }, 1500);
  });
  document.addEventListener('keydown', (e) => {
    // Space plays/pauses anywhere but in a field or on a button (the 3-D view included).
    if (e.key !== ' ' || e.target.closest('input, select, textarea, button, a, summary')) return;
    e.preventDefault();
    togglePlay();
  });
  let resizeTimer = 0;
  window.addEventListener('resize', () => {
    clearTimeout(resizeTimer);
    resizeTimer = setTimeout(() => { views.resizeAll(state); views.drawAll(state); }, 120);
  });
  $('btn-view-3d').addEventListener('click', () => state.path?.look(-50, 25));
  $('btn-view-top').addEventListener('click', () => state.path?.look(0, 89));
  setupEmbed($('btn-embed'), $('embed-dialog'), () => state);
  setupSweep({ getScenario: () => state.scenario, labels: state.labels });
  setupFamily({ getScenario: () => state.scenario, labels: state.labels, infos: state.infos });
  // Any trap of the core that escaped a handler: recover instead of a dead page.
  window.addEventListener('unhandledrejection', (e) => {
    if (!isTrap(e.reason)) return;
    e.preventDefault();
    recover(e.reason);
  });
  window.addEventListener('error', (e) => {
    if (!isTrap(e.error ?? e.message)) return;
    e.preventDefault();
    recover(e.error ?? e.message);
  });
}

/**
 * An embed with three or more panels shows one at a time, chosen by tabs, so that each fits
 * the frame (800×600 and up); two panels sit side by side.
 */
function embedTabs(plots) {
  const panels = plots.map((p) => document.querySelector(`[data-plot="${p}"]`)).filter(Boolean);
  // Two panels sit side by side (style.css); three or more get tabs.
  if (panels.length === 2) document.body.classList.add('embed-two');
  if (panels.length < 3) return;
  const bar = document.createElement('div');
  bar.id = 'embed-tabs';
  bar.setAttribute('role', 'tablist');
  const show = (i) => {
    panels.forEach((p, j) => { p.hidden = j !== i; });
    for (const [j, b] of [...bar.children].entries()) b.setAttribute('aria-selected', String(j === i));
    views.resizeAll(state);
    views.drawAll(state);
  };
  panels.forEach((p, i) => {
    const b = document.createElement('button');
    b.type = 'button';
    b.setAttribute('role', 'tab');
    b.dataset.tab = p.dataset.plot;
    b.textContent = p.querySelector('h2')?.firstChild?.textContent.trim() ?? p.dataset.plot;
    b.addEventListener('click', () => show(i));
    bar.appendChild(b);
  });
  $('key').before(bar);
  panels.forEach((p, j) => { p.hidden = j !== 0; });
  bar.firstChild.setAttribute('aria-selected', 'true');
}

async function main() {
  let module;
  try {
    module = await core.load();
  } catch (e) {
    state.messages.url = [`The WebAssembly core failed to load (${e?.message ?? e}). Build it with scripts/build-web.sh.`];
    views.renderMessages(state);
    return;
  }
  state.paper = core.paperTables();
  state.infos = core.caseInfo();
  state.labels = core.labels();
  state.presets = presetButtons(core.presetNames()).map((p) => ({ ...p, json: JSON.stringify(core.preset(p.id)) }));
  if (new URL(location.href).searchParams.get('workers') !== '0') runner.startWorkers(module);
  bound.module = module;
  const view = readUrl(location.href);
  state.view = { embed: view.embed, plots: view.plots, hidden: [] };
  state.messages.url = view.errors;
  const named = readPreset(location.href, core.presetNames());
  if (named.error) state.messages.url.push(named.error);
  if (view.embed) document.body.classList.add('embed');
  for (const sec of document.querySelectorAll('[data-plot]')) sec.hidden = !state.view.plots.includes(sec.dataset.plot);
  if (view.embed) embedTabs(state.view.plots);
  wire();
  renderExplain($('explain-body'), state.infos, state.presets);
  $('explain').open = !view.embed && window.innerWidth >= 1000;
  // For the end-to-end tests: a hash of every number on display.
  globalThis.cloeTest = { digest: () => digestStore(state.store), cspViolations, forecastPlot: () => state.plots?.forecast.u.data.map((a) => Array.from(a)), ghosts: () => state.ghosts.slice() };

  if (view.scenario) {
    // A short link's hash holds only the fields that differ from its ?preset=.
    const err = applyScenario(named.preset ? overlay(core.preset(named.preset), view.scenario) : view.scenario, { fromUrl: true });
    if (err === null) return;
    state.messages.url.push(`The link's scenario is invalid: ${err}. Showing the defaults.`);
  }
  applyScenario(core.preset(named.preset ?? 'paper'));
}

main();
