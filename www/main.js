// cloe-drone playground: wiring only. The core (core.js), the state (state.js), running
// (runner.js), the views (views.js, controls.js, tables.js, sweep.js) and the URL (url.js).
import * as core from './core.js';
import { createState, digestStore, presetButtons } from './state.js';
import { Runner } from './runner.js';
import { readUrl, encodeScenario, PLOTS } from './url.js';
import { renderControls, markInvalid } from './controls.js';
import { setupSweep } from './sweep.js';
import * as views from './views.js';

const $ = (id) => document.getElementById(id);
const state = createState();
state.view.plots = PLOTS.slice();

const runner = new Runner(core, state, {
  started: (mainThread) => views.showBusy(state, mainThread),
  progress: (live) => views.updateClock(state, live),
  frame: () => {
    views.drawAll(state);
    views.updateClock(state);
  },
  playing: (on) => views.showPlaying(on),
  failed: (message) => {
    state.messages.run = [message];
    views.renderMessages(state);
  },
  finished: (timing) => {
    const d0 = performance.now();
    views.drawAll(state);
    const draw = performance.now() - d0;
    views.updateClock(state);
    state.timing = { ...timing, draw, wall: performance.now() - timing.t0 };
    views.showDone(state, state.timing);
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

/**
 * Validates `candidate` with the core; on success makes it the scenario, updates URL and
 * controls, and re-runs (only what changed). On failure keeps the current run and shows the
 * error at its field. Returns the error message or null.
 */
function applyScenario(candidate, { rerender = true, fromUrl = false } = {}) {
  let s;
  try {
    s = core.normalizeScenario(candidate);
  } catch (e) {
    const err = core.coreError(e);
    if (fromUrl) return err.message;
    state.messages.config = err.message;
    views.renderMessages(state);
    markInvalid($('controls'), err.field);
    return err.message;
  }
  state.messages.config = null;
  state.scenario = s;
  state.isPaper = paperLike(s);
  const hash = '#' + encodeScenario(s);
  if (location.hash !== hash) history.replaceState(null, '', location.pathname + location.search + hash);
  $('open-full').href = location.pathname + hash;
  if (rerender) renderControls($('controls'), s, onControlChange, state);
  markInvalid($('controls'), null);
  const match = matchingPreset(s);
  for (const b of document.querySelectorAll('#preset-buttons button')) b.setAttribute('aria-pressed', String(b.dataset.preset === match));
  const before = state.cases.join();
  runner.load();
  state.theta = state.pg.report().cases[0]?.theta_true ?? state.paper.theta_true;
  // Rebuilding the charts costs a layout and paint of ≈ 0.1 s: only when the case set changes.
  if (!state.plots || before !== state.cases.join()) views.buildPlots(state);
  views.renderMessages(state);
  runner.rerun();
  return null;
}

function onControlChange(next, { structural, error } = {}) {
  if (error) {
    state.messages.config = error;
    views.renderMessages(state);
    return;
  }
  applyScenario(next, { rerender: structural });
}

function download(name, type, text) {
  const a = document.createElement('a');
  a.href = URL.createObjectURL(new Blob([text], { type }));
  a.download = name;
  document.body.appendChild(a);
  a.click();
  setTimeout(() => { URL.revokeObjectURL(a.href); a.remove(); }, 0);
}

function wire() {
  for (const p of state.presets) {
    const b = document.createElement('button');
    b.type = 'button';
    b.dataset.preset = p.id;
    b.textContent = p.label;
    b.setAttribute('aria-pressed', 'false');
    b.addEventListener('click', () => applyScenario(core.preset(p.id)));
    $('preset-buttons').appendChild(b);
  }
  const speed = () => Number($('speed').value);
  const togglePlay = () => (state.playing ? runner.pause() : runner.play(speed));
  $('btn-play').addEventListener('click', togglePlay);
  $('btn-step').addEventListener('click', () => runner.step(0.1));
  $('btn-reset').addEventListener('click', () => runner.reset());
  $('btn-end').addEventListener('click', () => (state.pg.stepsTaken() === 0 ? runner.rerun() : runner.runToEnd()));
  // Exports need the full run in this thread: after a worker run, it is finished here first.
  $('btn-csv').addEventListener('click', () => download('cloe-run.csv', 'text/csv', runner.finished().csv()));
  $('btn-json').addEventListener('click', () => {
    const pg = runner.finished();
    download('cloe-run.json', 'application/json', JSON.stringify({ scenario: pg.scenario(), report: pg.report() }, null, 2));
  });
  $('btn-share').addEventListener('click', async () => {
    try {
      await navigator.clipboard.writeText(location.href);
      $('btn-share').textContent = 'Link copied';
    } catch {
      state.messages.run = [`Copy this link: ${location.href}`];
      views.renderMessages(state);
    }
    setTimeout(() => { $('btn-share').textContent = 'Copy link'; }, 1500);
  });
  document.addEventListener('keydown', (e) => {
    if (e.key !== ' ' || e.target.closest('input, select, textarea, button, a, canvas')) return;
    e.preventDefault();
    togglePlay();
  });
  let resizeTimer = 0;
  window.addEventListener('resize', () => {
    clearTimeout(resizeTimer);
    resizeTimer = setTimeout(() => { views.resizeAll(state); views.drawAll(state); }, 120);
  });
  setupSweep({ getScenario: () => state.scenario, labels: state.labels });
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
  const view = readUrl(location.href);
  state.view = { embed: view.embed, plots: view.plots };
  state.messages.url = view.errors;
  if (view.embed) document.body.classList.add('embed');
  for (const sec of document.querySelectorAll('[data-plot]')) sec.hidden = !state.view.plots.includes(sec.dataset.plot);
  wire();
  // For the end-to-end tests: a hash of every number on display.
  globalThis.cloeTest = { digest: () => digestStore(state.store) };

  if (view.scenario) {
    const err = applyScenario(view.scenario, { fromUrl: true });
    if (err === null) return;
    state.messages.url.push(`The link's scenario is invalid: ${err}. Showing the defaults.`);
  }
  applyScenario(core.preset('paper'));
}

main();
