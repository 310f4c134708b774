// Applying a scenario to the page: the core validates it; a valid one becomes the page's
// scenario (the URL, the controls, the preset buttons show it) and runs, re-running only what
// changed; an invalid one keeps the current run and shows the core's message at its control.
// Also the controls' change handler and the "stale" marker over the plots.
//
// `page` is `{ state, runner, apply, recover }` (made in app.js): `page.recover(e)` handles a
// trap of the core (recover.js), `page.apply` is `applyScenario` bound to the page.
import * as core from './core.js';
import { encodeScenario, carries } from './url.js';
import { renderControls, showFieldErrors, syncEditor, setPath } from './controls.js';
import * as views from './views.js';

const $ = (id) => document.getElementById(id);

/**
 * Validates `candidate` with the core; on success makes it the scenario, updates URL and
 * controls, and re-runs (only what changed). On failure keeps the current run and shows the
 * error at its field (`path`, named `label`; the JSON editor's with `editor`). `fromUrl`: a
 * link's scenario, whose error the caller shows. `rerender`: rebuild the controls.
 * `keepCoreMessage`: keep the core's message (a trap's, recover.js). `push`: a new entry in
 * the browser's history (a preset chosen; Back returns to the scenario before), where typing
 * replaces the current one. Returns the error message or null.
 */
export function applyScenario(page, candidate, { rerender = true, fromUrl = false, path = null, label = null, editor = false, keepCoreMessage = false, push = false } = {}) {
  const { state, runner } = page;
  let s;
  try {
    s = core.normalizeScenario(candidate);
  } catch (e) {
    const err = core.coreError(e);
    if (fromUrl) return err.message;
    showRejected(state, err, { path, label, editor });
    return err.message;
  }
  if (!keepCoreMessage) state.messages.core = null;
  state.messages.config = null;
  if (path) delete state.messages.fields[path];
  // Rebuilt controls show the scenario in effect: no control holds a rejected value then.
  if (rerender) state.messages.fields = {};
  state.scenario = s;
  state.isPaper = paperLike(state, s);
  writeUrl(s, push);
  showScenario(page, s, { rerender, editor });
  const before = state.cases.join();
  try {
    runner.load();
  } catch (e) {
    if (!core.isTrap(e)) throw e;
    page.recover(e);
    return String(e?.message ?? e);
  }
  // An embed has no Playground here: its drone's Θ comes with its run's report (app.js).
  state.theta = state.pg?.report().cases[0]?.theta_true ?? state.paper.theta_true;
  // Rebuilding the charts costs a layout and paint of ≈ 0.1 s: only when the case set changes.
  if (!state.plots || before !== state.cases.join()) views.buildPlots(state);
  views.renderMessages(state);
  refreshStale(state);
  runner.rerun();
  return null;
}

/** A candidate the core rejected (`err`, from `coreError`): its message at its control or the editor's. */
function showRejected(state, err, { path, label, editor }) {
  if (path) state.messages.fields[path] = fieldMessage(label ?? path, err.message, err.field === path);
  else state.messages.config = err.message;
  showFieldErrors($('controls'), state.messages.fields, path ? null : err.field);
  if (editor) $('controls').querySelector('textarea[data-path=""]')?.setAttribute('aria-invalid', 'true');
  views.renderMessages(state);
  refreshStale(state);
}

/**
 * The URL carries `s` in its hash, read over the link's ?preset=: the preset is dropped when
 * it has a field the scenario lacks (e.g. intent's reference.switch turned off), which
 * reloading would restore. "Open in playground" links to the same scenario.
 */
function writeUrl(s, push = false) {
  const hash = '#' + encodeScenario(s);
  const query = new URLSearchParams(location.search);
  const named = query.get('preset');
  if (named !== null && core.presetNames().includes(named) && !carries(core.preset(named), s, s)) query.delete('preset');
  const search = query.get('preset') === named ? location.search : (query.toString() ? `?${query}` : '');
  if (location.hash !== hash || search !== location.search) history[push ? 'pushState' : 'replaceState'](null, '', location.pathname + search + hash);
  $('open-full').href = location.pathname + hash;
}

/** The controls (rebuilt with `rerender`), the JSON editor and the preset buttons show `s`. */
function showScenario(page, s, { rerender, editor }) {
  const { state } = page;
  const root = $('controls');
  // An embed has no controls on display: none are built.
  if (rerender && !state.view.embed) renderControls(root, s, (next, meta) => onControlChange(page, next, meta), state);
  syncEditor(root, s, { force: editor });
  showFieldErrors(root, state.messages.fields);
  const match = matchingPreset(state, s);
  for (const b of document.querySelectorAll('#preset-buttons button')) b.setAttribute('aria-pressed', String(b.dataset.preset === match));
}

/**
 * The controls' `onChange` (see `renderControls`): applies `next`, or shows why there is
 * none (`error`: the JSON editor's text does not parse; `next === null`: a control's text is
 * not a finite number, or `message` says what is wrong with it).
 */
export function onControlChange(page, next, { structural = false, error, path = null, label = null, text, message, editor = false } = {}) {
  const { state } = page;
  if (error) {
    state.messages.config = error;
    $('controls').querySelector('textarea[data-path=""]')?.setAttribute('aria-invalid', 'true');
    views.renderMessages(state);
    refreshStale(state);
    return;
  }
  if (next === null) {
    // Not a finite number: the core's range for the field, without running anything.
    const shown = text === '' ? 'an empty field' : `“${text.length > 24 ? text.slice(0, 24) + '…' : text}”`;
    state.messages.fields[path] = message ? `${label}: ${message}.` : `${label}: ${shown} is not a finite number; ${allowedRange(state, path)}.`;
    showFieldErrors($('controls'), state.messages.fields);
    views.renderMessages(state);
    refreshStale(state);
    return;
  }
  applyScenario(page, next, { rerender: structural, path, label, editor });
}

/** The "stale" marker: shown while a control holds a value not applied, or a run was stopped. */
export function refreshStale(state) {
  const invalid = Object.keys(state.messages.fields).length > 0 || state.messages.config !== null;
  if (invalid) state.stale = 'The controls hold a value that is not valid (marked in red): the plots and tables show the last valid run.';
  else if (document.body.dataset.state !== 'stopped') state.stale = null;
  views.showStale(state);
}

/** Whether `s` is the paper's scenario, whichever of the paper's cases are enabled. */
function paperLike(state, s) {
  const paper = core.preset('paper');
  const a = structuredClone(s);
  for (const i of state.infos) if (i.paper && a.cases[i.key]) a.cases[i.key].enabled = paper.cases[i.key].enabled;
  return JSON.stringify(a) === JSON.stringify(paper);
}

/** The id of the preset that `s` is, or null. */
function matchingPreset(state, s) {
  const j = JSON.stringify(s);
  return state.presets.find((p) => p.json === j)?.id ?? null;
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
function allowedRange(state, path) {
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
