// cloe-drone playground: wiring only (loaded by main.js, the page's entry, once an embed's
// turn has come). It makes the state (state.js), the runner (runner.js)
// and Table II's bound (bound.js), connects the runner's events to the views (views.js) and
// the page's buttons to their actions, and starts from the URL. What the actions do lives in
// apply.js (a scenario applied and run), recover.js (a trap of the core), export.js (CSV and
// JSON), share.js (links, embed snippet), embed.js (panels and embed layout), sweep.js and
// family.js (their panels), controls.js (the scenario controls); the core behind core.js.
import * as core from './core.js';
import { createState, registerPageState, presetButtons, scenarioWith, expectedSeconds, aboutSeconds, MAX_WORKERS } from './state.js';
import { Runner } from './runner.js';
import { readUrl, readPreset, readEmbedOptions, startTime, overlay, sameValue, nearest, PLOTS } from './url.js';
import { setupCopyLink, setupEmbed } from './share.js';
import { setupSweep } from './sweep.js';
import { setupFamily } from './family.js';
import { BoundSlot } from './bound.js';
import { RefineSlot } from './refine.js';
import { applyScenario, refreshStale } from './apply.js';
import { recover, recoverEscapedTraps } from './recover.js';
import { downloadCsv, downloadJson } from './export.js';
import { layoutPanels, fitEmbed } from './embed.js';
import { watchAway } from './lazy.js';
import { Playback, storeUntil } from './playback.js';
import * as views from './views.js';
import { renderExplain, presetSentence } from './explain.js';
import { yieldToEventLoop } from './util.js';

const $ = (id) => document.getElementById(id);
const state = createState();
registerPageState(state);
state.view.plots = PLOTS.slice();
// Table II's bound: its column changes the tables' size, which an embed fits again.
const bound = new BoundSlot(state, () => {
  views.drawTables(state);
  fitEmbed(state);
}, () => views.drawBoundNote(state));
// The batch refine under the tables (on request).
const refine = new RefineSlot(state, () => fitEmbed(state));
/** An embed's playhead over its finished run (playback.js); the full page plays the core. */
const playback = new Playback({
  show: (time) => showUntil(time),
  playing: (on) => views.showPlaying(on),
  speed: () => Number($('speed').value),
});

/** What the actions act on: the state and the runner, and the two actions that call each other. */
const page = {
  state,
  runner: null,
  apply: (candidate, opts) => applyScenario(page, candidate, opts),
  recover: (e) => recover(page, e),
};

page.runner = new Runner(core, state, {
  started: (mainThread) => {
    bound.cancel();
    refine.cancel();
    playback.clear();
    views.showBusy(state, mainThread);
  },
  progress: (live) => views.updateClock(state, live),
  preview: () => views.drawAll(state),
  frame: () => {
    views.drawAll(state);
    views.updateClock(state);
    bound.follow();
    refine.follow();
  },
  playing: (on) => views.showPlaying(on),
  failed: (message, error) => {
    if (error && core.isTrap(error)) {
      page.recover(error);
      return;
    }
    views.showMessage(state, message);
  },
  stopped: (time) => {
    state.stale = `Stopped at t = ${time.toFixed(2)} s of ${state.scenario.horizon} s: the plots and tables do not show the controls' scenario to its horizon. Run to end runs it.`;
    views.showStopped(state, time);
  },
  finished: (timing) => {
    const d0 = performance.now();
    if (state.view.embed) {
      finishEmbed().then(() => done(timing, performance.now() - d0));
      return;
    }
    views.drawAll(state);
    views.updateClock(state);
    done(timing, performance.now() - d0);
  },
});
const { runner } = page;

/** A run drawn (`draw` ms): its timing shown, kept as the last good run, its bound followed. */
function done(timing, draw) {
  state.timing = { ...timing, draw, wall: performance.now() - timing.t0 };
  views.showDone(state, state.timing);
  state.lastGood = state.scenario;
  state.lastRun = { report: state.report, scenario: state.scenario };
  state.traps = 0;
  refreshStale(state);
  bound.follow();
  refine.follow();
}

/**
 * An embed's finished run: fitted to the frame, then drawn up to the playhead one chart per
 * task (a same-site frame shares its page's thread), then handed to the playback.
 */
async function finishEmbed() {
  await yieldToEventLoop();
  state.theta = state.report.cases[0]?.theta_true ?? state.theta;
  state.full = state.store;
  const time = playback.time;
  state.store = storeUntil(state.full, time);
  await fitEmbed(state);
  await views.drawSliced(state);
  // The tables' size is known once drawn; a chart made only now had no title to fit by.
  await fitEmbed(state, { chartsToo: document.documentElement.scrollHeight > window.innerHeight });
  playback.load(state.full, state.scenario.horizon, time, { drawn: true });
  showClock(time);
}

/**
 * One button per preset (`state.presets`), each applying its preset. An embed shows no
 * preset strip (its header is hidden): its buttons (which still say which preset is applied)
 * get no run-time estimate, ≈ 25 ms of its thread, which a same-site embed shares with its
 * page.
 */
function wirePresets() {
  // The phone's cue that the strip scrolls names how many there are.
  $('presets-label').dataset.count = String(state.presets.length);
  for (const p of state.presets) {
    const b = document.createElement('button');
    b.type = 'button';
    b.dataset.preset = p.id;
    // Its expected run time on this machine class, before it is run.
    if (state.view.embed) {
      b.append(p.label);
    } else {
      const about = aboutSeconds(expectedSeconds(JSON.parse(p.json), state.infos, state.labels.droneCost, { cores: 2, maxWorkers: MAX_WORKERS }));
      b.append(p.label, Object.assign(document.createElement('span'), { className: 'preset-time', textContent: ` · ${about}` }));
      b.title = `${presetSentence(p.id) ?? p.label} Runs in ${about} on a 2-core machine.`;
    }
    b.setAttribute('aria-pressed', 'false');
    b.addEventListener('click', () => page.apply(core.preset(p.id), { push: true }));
    $('preset-buttons').appendChild(b);
  }
}

/** Play, Step, Reset, Stop, Run to end, and the space bar that plays or pauses. */
function wireTransport() {
  const speed = () => Number($('speed').value);
  // An embed plays its finished run (playback.js); the full page steps the core.
  const togglePlay = () => (state.view.embed ? playback.toggle() : state.playing ? runner.pause() : runner.play(speed));
  $('btn-play').addEventListener('click', togglePlay);
  $('btn-step').addEventListener('click', () => runner.step(0.1));
  $('btn-reset').addEventListener('click', () => (state.view.embed ? (playback.pause(), playback.seek(0)) : runner.reset()));
  $('btn-stop').addEventListener('click', () => runner.stop());
  wireDefaults();
  $('btn-end').addEventListener('click', () => {
    if (state.view.embed && playback.full) {
      playback.pause();
      playback.seek(state.scenario.horizon);
    } else if (state.view.embed || state.pg.stepsTaken() === 0) runner.rerun();
    else runner.runToEnd();
  });
  // The control last pressed with a mouse, pen or finger (null once Tab moves the focus).
  let pointed = null;
  document.addEventListener('pointerdown', (e) => { pointed = e.target.closest?.('button, a, summary') ?? null; }, true);
  document.addEventListener('keydown', (e) => {
    if (e.key === 'Tab') pointed = null;
    // Space plays/pauses anywhere but in a field, or on a button, link or summary reached by
    // keyboard (Space presses it); one just clicked keeps no claim on Space.
    if (e.key !== ' ' || e.target.closest('input, select, textarea')) return;
    const control = e.target.closest('button, a, summary');
    if (control && control !== pointed) return;
    e.preventDefault();
    togglePlay();
  });
}

/**
 * "Reset to defaults": the scenario of the preset nearest to the one on display (as `cloe
 * defaults --preset NAME` prints it), its name in the button's tooltip.
 */
function wireDefaults() {
  const b = $('btn-defaults');
  const target = () => nearest(state.scenario, Object.fromEntries(state.presets.map((p) => [p.id, JSON.parse(p.json)])))?.id ?? 'paper';
  const name = () => { b.title = `Reset to the defaults of the preset “${target()}” (as cloe defaults --preset ${target()} prints them)`; };
  b.addEventListener('pointerenter', name);
  b.addEventListener('focus', name);
  b.addEventListener('click', () => page.apply(core.preset(target()), { push: true }));
}

/** An embed shows its finished run up to the playhead `time` (s). */
function showUntil(time) {
  state.store = storeUntil(state.full, time);
  views.drawAll(state);
  showClock(time);
}

/** An embed's clock and progress bar at the playhead `time` (s). */
function showClock(time) {
  const h = state.scenario.horizon;
  $('clock').textContent = `t = ${time.toFixed(2)} s / ${h} s`;
  $('progress').value = h > 0 ? time / h : 1;
}

/**
 * The phone's jump links scroll to their part without touching the URL's hash, which holds
 * the scenario.
 */
function wireJumps() {
  for (const a of document.querySelectorAll('#jump a[data-jump]')) {
    a.addEventListener('click', (e) => {
      e.preventDefault();
      $(a.dataset.jump).scrollIntoView({ block: 'start' });
    });
  }
}

function wire() {
  wirePresets();
  wireJumps();
  wireTransport();
  refine.wire();
  // Exports need the full run in this thread: after a worker run, it is finished here first.
  $('btn-csv').addEventListener('click', () => downloadCsv(page));
  $('btn-json').addEventListener('click', () => downloadJson(page));
  // The short link: the nearest preset and only the fields that differ from it.
  setupCopyLink($('btn-share'), () => state, (text) => views.showMessage(state, text));
  let resizeTimer = 0;
  window.addEventListener('resize', () => {
    clearTimeout(resizeTimer);
    resizeTimer = setTimeout(() => {
      views.resizeAll(state);
      fitEmbed(state);
      views.drawAll(state);
    }, 120);
  });
  $('btn-view-3d').addEventListener('click', () => state.path?.look(-50, 25));
  $('btn-view-top').addEventListener('click', () => state.path?.look(0, 89));
  $('btn-path-png').addEventListener('click', () => state.path && import('./snapshot.js').then((m) => m.savePath(state.path)));
  setupEmbed($('btn-embed'), $('embed-dialog'), () => state);
  setupSweep(state);
  setupFamily(state);
  // A change of the system's light or dark theme redraws the canvases in its colours.
  window.matchMedia('(prefers-color-scheme: dark)').addEventListener('change', () => {
    if (!state.plots) return;
    views.buildPlots(state);
    views.drawAll(state);
  });
  // Back, Forward and an edit of the hash (#s=…) show the URL's scenario.
  window.addEventListener('popstate', fromHistory);
  window.addEventListener('hashchange', fromHistory);
  recoverEscapedTraps(page);
}

/**
 * The scenario of the URL after Back, Forward or an edit of its hash, applied unless it is
 * the one on display (popstate and hashchange both fire for one change); a bad one shows its
 * message and keeps the run.
 */
function fromHistory() {
  const view = readUrl(location.href);
  const named = readPreset(location.href, core.presetNames());
  const candidate = view.scenario ? (named.preset ? overlay(core.preset(named.preset), view.scenario) : view.scenario) : core.preset(named.preset ?? 'paper');
  state.messages.url = view.errors;
  try {
    if (sameValue(core.normalizeScenario(candidate), state.scenario)) return;
  } catch {
    // Invalid: applying it shows why.
  }
  const err = page.apply(candidate, { fromUrl: true });
  if (err !== null) state.messages.url.push(`The link's scenario is invalid: ${err}. The run on display stays.`);
  views.renderMessages(state);
}

/** An embed's playback pauses while the frame is far from view or the page hidden, and resumes. */
function pauseWhenAway() {
  let paused = false;
  watchAway(document.documentElement, (away) => {
    if (away && playback.on) {
      paused = true;
      playback.pause();
    } else if (!away && paused) {
      paused = false;
      playback.play();
    }
  });
}

/** The start's options from the URL (url.js `readEmbedOptions`), their messages shown. */
function startOptions(view) {
  const opts = readEmbedOptions(location.href, { embed: view.embed, plots: view.plots, caseNumbers: state.infos.map((i) => i.number) });
  state.messages.url.push(...opts.errors);
  playback.pending = opts.autoplay;
  return opts;
}

/** `candidate` with only the cases of `cases=` enabled (unchanged without it or if invalid: the core says why). */
function withCases(candidate, cases) {
  if (!cases) return candidate;
  try {
    return scenarioWith(core.normalizeScenario(candidate), state.infos, cases);
  } catch {
    return candidate;
  }
}

/**
 * Starts the page from the URL (`view`: url.js `readUrl`); an embed comes here once its turn
 * has come (main.js).
 */
export async function start(view) {
  if (view.embed) pauseWhenAway();
  let module;
  try {
    module = await core.load();
  } catch (e) {
    state.messages.url = [`The WebAssembly core failed to load (${e?.message ?? e}). Build it with scripts/build-web.sh.`];
    views.renderMessages(state);
    document.body.dataset.state = 'error';
    return;
  }
  // An embed may share its page's thread (a same-site frame): its start is cut into tasks.
  const turn = () => (view.embed ? yieldToEventLoop() : null);
  await turn();
  state.paper = core.paperTables();
  state.infos = core.caseInfo();
  state.labels = core.labels();
  await turn();
  state.presets = presetButtons(core.presetNames()).map((p) => ({ ...p, json: JSON.stringify(core.preset(p.id)) }));
  await turn();
  // An embed runs on one worker: several embeds on a page share the machine's cores.
  if (new URL(location.href).searchParams.get('workers') !== '0') runner.startWorkers(module, view.embed ? 1 : MAX_WORKERS);
  bound.module = module;
  refine.module = module;
  state.view = { embed: view.embed, plots: view.plots, hidden: [] };
  state.messages.url = view.errors;
  const named = readPreset(location.href, core.presetNames());
  if (named.error) state.messages.url.push(named.error);
  const opts = startOptions(view);
  await turn();
  layoutPanels(state, opts);
  await turn();
  wire();
  if (!view.embed) renderExplain($('explain-body'), state.infos, state.presets);

  await turn();
  let err = 'none';
  if (view.scenario) {
    // A short link's hash holds only the fields that differ from its ?preset=.
    err = page.apply(withCases(named.preset ? overlay(core.preset(named.preset), view.scenario) : view.scenario, opts.cases), { fromUrl: true });
    if (err !== null) state.messages.url.push(`The link's scenario is invalid: ${err}. Showing the defaults.`);
  }
  if (err !== null) page.apply(withCases(core.preset(named.preset ?? 'paper'), opts.cases));
  const start = startTime(opts.t, state.scenario.horizon);
  if (start.error) state.messages.url.push(start.error);
  playback.time = start.t;
  views.renderMessages(state);
  if (!view.embed) return;
  await turn();
  fitEmbed(state);
  // The charts are made while the worker computes, one per task.
  await views.makeCharts(state);
}

