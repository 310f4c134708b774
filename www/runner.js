// Running the scenario: play, step, reset and run to the end on the main-thread Playground,
// and re-runs to the horizon on Web Workers (as many as the split of the cases over the
// machine's cores wants, `splitCases`) that keep their own Playgrounds and re-run only what
// a change touched. A new run cancels the one in progress at once (AbortController;
// a superseded worker is terminated and respawned). The core is passed in (`core.js`), so
// this module imports no wasm and `mergeResults`/`applyReply` can be unit-tested in Node.
import { emptyStore, appendHistory, splitCases, assignGroups, scenarioWith, caseCosts, MAX_WORKERS } from './state.js';
import { WorkerSlot } from './workers.js';
import { yieldToEventLoop } from './util.js';

/** Time budget of one slice of a main-thread run before yielding to the browser (ms). */
const SLICE_MS = 60;
/** Redraw period while playing (ms). */
const DRAW_MS = 100;

const toArray = (a) => Array.from(a);

/** The history series each panel draws (see core.js `readHistory`'s `parts`). */
const PANEL_PARTS = { path: ['q', 'y', 'w'], states: ['q', 'y', 'w'], theta: ['thetaHat'], errors: ['q', 'w', 'theory'] };

/**
 * The history series an embed's panels draw (`view`: state.view), null (all) for the full
 * page, whose exports and re-runs want every series.
 * @param {{ embed: boolean, plots: string[] }} view
 */
export function historyParts(view) {
  if (!view.embed) return null;
  return [...new Set(view.plots.flatMap((p) => PANEL_PARTS[p] ?? []))];
}

/** The panels that draw forecasts: the path's ghost curves, the forecast panel, a table. */
const FORECAST_PANELS = ['path', 'forecast', 'tables'];

/**
 * The scenario a worker runs for the display `view` (state.view): an embed whose panels draw
 * no forecast runs without them (rolling the model ahead at every forecast is most of a run's
 * cost with forecasts on; nothing else depends on them), the full page the scenario as it is.
 * @param {object} scenario
 * @param {{ embed: boolean, plots: string[] }} view
 */
export function workerScenario(scenario, view) {
  if (!view.embed || !scenario.forecast?.enabled || view.plots.some((p) => FORECAST_PANELS.includes(p))) return scenario;
  return { ...scenario, forecast: { ...scenario.forecast, enabled: false } };
}

/**
 * A worker's part of the results after a reply, as the page keeps it (a mirror of the
 * worker's Playground): `{ scenario, group, drone: { t, q, y, thetaTrue }, top, cases: { [n]: { w, thetaHat,
 * theory, forecastPaths, report } } }`. Pure: returns a new object; the cases of `group` that did not re-run
 * keep their data from `mirror`, cases outside `group` are dropped.
 * @param {object | null} mirror the part before the reply
 * @param {object} reply the worker's reply: `{ rerun: { drone, cases }, history, top, reports }`
 * @param {object} scenario the scenario the worker ran (its group enabled)
 * @param {number[]} group the worker's cases
 */
export function applyReply(mirror, reply, scenario, group) {
  const h = reply.history;
  const drone = h.t ? { t: toArray(h.t), q: h.q.map(toArray), y: h.y.map(toArray), thetaTrue: (h.thetaTrue ?? []).map(toArray) } : mirror?.drone ?? null;
  const cases = {};
  for (const n of group) {
    const d = h.cases[n];
    if (d) {
      cases[n] = {
        w: d.w.map(toArray),
        thetaHat: d.thetaHat.map(toArray),
        theory: Object.fromEntries(Object.entries(d.theory).map(([k, v]) => [k, toArray(v)])),
        forecastPaths: d.forecastPaths ?? null,
        report: reply.reports[n],
      };
    } else if (mirror?.cases[n]) {
      cases[n] = mirror.cases[n];
    }
  }
  return { scenario, group: group.slice(), drone, top: reply.top ?? mirror?.top ?? null, cases };
}

/**
 * Merges the workers' parts into one history and one report, in the order `order` (the
 * enabled case numbers): the drone's series (identical in every part: the drone and the
 * noise do not depend on the cases) from the first part, each case's series and report from
 * the part that holds it (from the longest part if one stopped early because all its cases
 * diverged). Throws if a case is missing or the parts disagree on the drone.
 * @param {object[]} parts from `applyReply`
 * @param {number[]} order
 * @param {object[]} infos caseInfo of the cases in `order`
 * @returns {{ store: object, report: object }}
 */
export function mergeResults(parts, order, infos) {
  const withDrone = parts.filter((p) => p.drone);
  if (!withDrone.length) throw new Error('no part has the drone series');
  // A run stops when every one of its cases has stopped: a part whose cases all diverged
  // stops early, with a prefix of the drone. The longest part flew the drone as far as the
  // run of all cases does.
  const first = withDrone.reduce((a, p) => (p.drone.t.length > a.drone.t.length ? p : a));
  const len = first.drone.t.length;
  for (const p of withDrone) {
    const n = p.drone.t.length;
    const same = n === len && p.top.time === first.top.time;
    const stoppedEarly = n < len && p.top.time < first.top.time
      && Object.values(p.cases).every((c) => c.report?.diverged)
      && (n < 2 || p.drone.t[n - 2] === first.drone.t[n - 2]);
    if (!same && !stoppedEarly) throw new Error('the workers disagree on the drone (history length or time)');
  }
  const store = emptyStore(infos);
  store.t = first.drone.t;
  store.q = first.drone.q;
  store.y = first.drone.y;
  if (first.drone.thetaTrue?.length) store.thetaTrue = first.drone.thetaTrue;
  store.n = store.t.length;
  const reports = order.map((n, c) => {
    const part = parts.find((p) => p.cases[n]);
    if (!part) throw new Error(`no part holds case ${n}`);
    const d = part.cases[n];
    store.w[c] = d.w;
    store.thetaHat[c] = d.thetaHat;
    store.theory[c] = d.theory;
    store.forecastPaths[c] = d.forecastPaths ?? null;
    return d.report;
  });
  const report = { ...first.top, plant_diverged: withDrone.some((p) => p.top.plant_diverged), cases: reports };
  return { store, report };
}

/**
 * The display of a worker run in progress: from each running worker's part (`{ group, store }`,
 * the previews it sent appended to an `emptyStore` of its group's cases), one store of the
 * cases `order` (caseInfo `infos`) cut to the samples every part has reached, so that the
 * plots grow as the slowest worker advances. Null until every part has sent a sample. Pure.
 * @param {{ group: number[], store: object }[]} parts
 * @param {number[]} order
 * @param {object[]} infos caseInfo of the cases in `order`
 */
export function previewStore(parts, order, infos) {
  if (!parts.length || parts.some((p) => !p.store.n)) return null;
  const n = Math.min(...parts.map((p) => p.store.n));
  const cut = (a) => a.slice(0, n);
  const first = parts[0].store;
  const store = emptyStore(infos);
  store.t = cut(first.t);
  store.q = first.q.map(cut);
  store.y = first.y.map(cut);
  if (first.thetaTrue.some((a) => a.length)) store.thetaTrue = first.thetaTrue.map(cut);
  store.n = n;
  order.forEach((num, c) => {
    const part = parts.find((p) => p.group.includes(num));
    if (!part) return;
    const j = part.group.indexOf(num);
    store.w[c] = part.store.w[j].map(cut);
    store.thetaHat[c] = part.store.thetaHat[j].map(cut);
    store.theory[c] = Object.fromEntries(Object.entries(part.store.theory[j]).map(([k, v]) => [k, cut(v)]));
  });
  return store;
}

/** Least time between two redraws of a worker run's previews (ms). */
const PREVIEW_DRAW_MS = 1000;

/**
 * The previews of one worker run: each running worker's part (`part(group)`) collects what
 * its worker sent (`add`); once `on`, the display (`previewStore`) goes to `state.store`, the
 * report to null until the run finishes, and `drawn()` is called: at most every
 * PREVIEW_DRAW_MS, and never more than a tenth of the time on this thread (a long run's
 * display grows costly to draw; the workers share the cores with it).
 */
class Previews {
  constructor(state, infos, signal, drawn) {
    Object.assign(this, { state, infos, signal, drawn, parts: [], at: -Infinity, gap: PREVIEW_DRAW_MS, on: false });
  }

  part(group) {
    const infos = group.map((n) => this.state.infos.find((x) => x.number === n));
    const part = { group, infos, store: emptyStore(infos) };
    this.parts.push(part);
    return part;
  }

  /**
   * A part whose worker finished (`h` its whole history from t = 0): the display follows the
   * workers still running. A worker that ends before its first preview (a light group, a fast
   * machine) would otherwise hold every preview back until the whole run is done.
   */
  finish(part, h) {
    if (!this.on || this.signal.aborted || !h?.t) return;
    part.store = emptyStore(part.infos);
    appendHistory(part.store, part.infos, h);
  }

  add(part, h) {
    appendHistory(part.store, part.infos, h);
    const now = performance.now();
    if (!this.on || now - this.at < this.gap || this.signal.aborted) return;
    const store = previewStore(this.parts, this.state.cases, this.infos);
    if (!store) return;
    Object.assign(this.state, { store, report: null, source: 'workers' });
    this.drawn();
    this.at = performance.now();
    this.gap = Math.max(PREVIEW_DRAW_MS, 10 * (this.at - now));
  }
}

/**
 * Runs the scenario of `state` (see state.js). `hooks`: `started(mainThread)` when a run to
 * the horizon begins, `progress(live?)` while it advances (`live` = `{ progress, time }` of
 * the slowest worker; none on the main thread), `preview()` when a worker run from t = 0 has
 * put what it computed so far in `state.store` (the report is null until it finishes), `frame()` to redraw during play/step,
 * `finished(timing)` when a run to the horizon is done, `playing(on)`, `failed(message, error)`
 * (`error`: what was thrown, e.g. a trap of the core), `stopped(time)` after `stop()`.
 */
export class Runner {
  /**
   * @param {object} core the façade of core.js
   * @param {object} state from `createState()`
   * @param {object} hooks
   */
  constructor(core, state, hooks) {
    this.core = core;
    this.state = state;
    this.hooks = hooks;
    this.slots = null;
    this.controller = null;
    /** What the last `load` re-ran on the main thread (`update`'s answer and its ms), or null. */
    this.lastUpdate = null;
    /** Simulated time reached by the run in progress (for `stop`), null when none runs. */
    this.reached = null;
  }

  /** Fresh workers with no results (after a trap of the core in one of them). */
  respawnWorkers() {
    this.controller?.abort();
    for (const slot of this.slots ?? []) slot.respawn();
  }

  /**
   * Stops the run in progress at once (a worker run is abandoned, its workers respawned; a
   * main-thread run keeps what it computed) and calls `stopped(time)`. No-op when idle.
   */
  stop() {
    const time = this.reached;
    this.pause();
    if (time === null) return;
    this.controller?.abort();
    this.reached = null;
    if (this.state.source === 'pg' && this.state.pg) this.pull();
    this.hooks.frame();
    this.hooks.stopped(time);
  }

  /**
   * Runs to the horizon on module workers sharing the compiled `module`: up to `max` of
   * them, started as a split needs them (two at once, one for `max` = 1). False if
   * unsupported.
   */
  startWorkers(module, max = MAX_WORKERS) {
    try {
      this.module = module;
      this.maxWorkers = max;
      this.slots = Array.from({ length: Math.min(2, max) }, () => new WorkerSlot(module));
      return true;
    } catch {
      this.slots = null;
      return false;
    }
  }

  /**
   * The groups of cases of the next worker run, one per slot (`[]`: idle), slots added or
   * ended so that there is one per group: the split (`splitCases`, by the cases' costs on
   * this machine's cores) assigned to keep each case where it is held (`assignGroups`).
   */
  workerGroups() {
    const s = this.state;
    const held = this.slots.map((x) => (x.mirror ? Object.keys(x.mirror.cases).map(Number) : []));
    const split = splitCases(s.cases, s.infos, s.labels.droneCost, {
      cores: globalThis.navigator?.hardwareConcurrency || 2,
      maxWorkers: this.maxWorkers,
      costs: caseCosts(s.scenario, s.infos),
    });
    while (this.slots.length < split.length) {
      this.slots.push(new WorkerSlot(this.module));
      held.push([]);
    }
    let groups = assignGroups(split, held);
    // A worker left idle ends: its memory (its core's, grown for its run) goes back.
    const keep = groups.map((g, i) => g.length > 0 || i === 0);
    this.slots.forEach((slot, i) => { if (!keep[i]) slot.worker.terminate(); });
    this.slots = this.slots.filter((_, i) => keep[i]);
    groups = groups.filter((_, i) => keep[i]);
    return groups;
  }

  /** Cancels the run in progress (if any) and returns the signal of a new one. */
  begin() {
    this.controller?.abort();
    this.controller = new AbortController();
    return this.controller.signal;
  }

  get infos() {
    return this.state.cases.map((n) => this.state.infos.find((i) => i.number === n));
  }

  /**
   * Brings the main-thread Playground to the current scenario: a fresh one (at t = 0), or,
   * without workers and after a run to the horizon, `update` it, which re-runs only the
   * changed cases (see `runToEnd`). Throws like the core if the scenario is invalid.
   */
  load() {
    const s = this.state;
    if (s.view.embed && this.slots) {
      // An embed runs on its worker only and plays the finished run (playback.js): no
      // Playground on this thread (making one costs a long task).
      s.cases = s.infos.filter((i) => s.scenario.cases[i.key]?.enabled).map((i) => i.number);
      this.followPg();
      return;
    }
    if (!this.slots && s.pg?.done()) {
      const t0 = performance.now();
      const r = s.pg.update(s.scenario);
      this.lastUpdate = { drone: r.drone, cases: Array.from(r.cases), ms: performance.now() - t0 };
    } else {
      // With workers, this Playground is only played, stepped and exported: no tape.
      const pg = this.slots ? this.core.Playground.unrecorded(s.scenario) : new this.core.Playground(s.scenario);
      try {
        s.pg?.free();
      } catch {
        // A Playground left borrowed by a trap cannot be freed: dropped.
      }
      s.pg = pg;
      this.lastUpdate = null;
    }
    s.cases = Array.from(s.pg.caseNumbers());
    this.followPg();
  }

  /** The display follows the main-thread Playground from its current time. */
  followPg() {
    const s = this.state;
    s.source = 'pg';
    s.report = null;
    s.store = emptyStore(this.infos);
  }

  /** Copies what the main-thread Playground recorded since the last pull. */
  pull() {
    const { pg, store } = this.state;
    this.state.report = this.core.reportOf(pg);
    const infos = this.infos;
    if (pg.historyLength() === store.n) {
      // A forecast may be issued between two history samples: its path is new all the same.
      infos.forEach((_, c) => { store.forecastPaths[c] = pg.forecastPaths(c); });
      return;
    }
    const h = this.core.readHistory(pg, infos, {
      from: store.n,
      fromOf: (n) => Math.min(store.n, store.w[infos.findIndex((i) => i.number === n)][0].length),
    });
    appendHistory(store, infos, h);
  }

  /** Re-runs the scenario to the horizon: on the workers if there are, else on this thread. */
  rerun() {
    return this.slots ? this.runParallel() : this.runToEnd();
  }

  /**
   * Runs to the horizon on the workers, each re-running only what changed for its group of
   * cases since its last run, then merges the parts.
   */
  async runParallel() {
    this.pause();
    const signal = this.begin();
    const s = this.state;
    const t0 = performance.now();
    this.hooks.started();
    const infos = this.infos;
    const live = new Map();
    this.reached = 0;
    const previews = new Previews(s, infos, signal, () => this.hooks.preview?.());
    const onProgress = (i, part) => (p) => {
      if (p.preview) previews.add(part, p.preview);
      live.set(i, p);
      const ps = [...live.values()];
      const now = { progress: Math.min(...ps.map((x) => x.progress)), time: Math.min(...ps.map((x) => x.time)) };
      this.reached = now.time;
      this.hooks.progress(now);
    };
    const groups = this.workerGroups();
    const jobs = this.slots.map((slot, i) => {
      const group = groups[i];
      if (!group.length) {
        if (slot.mirror) slot.clear();
        return null;
      }
      const scenario = workerScenario(scenarioWith(s.scenario, s.infos, group), s.view);
      // Nothing changed for this group: its worker stays idle and its part is kept.
      if (slot.mirror && JSON.stringify(slot.mirror.scenario) === JSON.stringify(scenario)) return null;
      live.set(i, { progress: 0, time: 0 });
      const message = { type: 'run', scenario, parts: historyParts(s.view), preview: !s.view.embed };
      const part = previews.part(group);
      return slot.run(message, signal, onProgress(i, part)).then((reply) => {
        previews.finish(part, reply.history);
        live.delete(i);
        slot.mirror = applyReply(slot.mirror, reply, scenario, group);
        return reply;
      });
    });
    // Only a run on every worker from t = 0 is drawn as it advances (all its parts preview).
    previews.on = jobs.every(Boolean);
    let replies;
    try {
      replies = (await Promise.all(jobs)).filter(Boolean);
    } catch (e) {
      return this.workersFailed(e, signal);
    }
    if (signal.aborted) return;
    // The merge and the drawing in a task of their own: a same-site embed shares a thread.
    await yieldToEventLoop();
    if (signal.aborted) return;
    this.reached = null;
    let merged;
    try {
      merged = mergeResults(this.slots.map((x) => x.mirror).filter(Boolean), s.cases, infos);
    } catch (e) {
      // Never a page stuck "running": the main thread runs it instead, and says so.
      this.reached = null;
      this.respawnWorkers();
      this.hooks.failed(`The workers' results could not be merged (${e.message}); running on the main thread.`);
      return this.runToEnd();
    }
    Object.assign(s, { store: merged.store, report: merged.report, source: 'workers', workerMemory: this.slots.map((x) => x.memory) });
    const rerun = new Set(replies.flatMap((r) => r.rerun.cases));
    this.hooks.finished({
      t0,
      compute: Math.max(0, ...replies.map((r) => r.ms)),
      steps: Math.max(s.pg?.stepsTotal() ?? 0, ...replies.map((r) => r.steps)),
      mode: `${this.slots.length} worker${this.slots.length === 1 ? '' : 's'}`,
      rerun: s.cases.filter((n) => rerun.has(n)),
      drone: replies.some((r) => r.rerun.drone),
    });
  }

  /**
   * A worker run that threw `e` (unless `signal` was aborted): after a trap of the core, the
   * page goes back to a valid run on fresh workers; otherwise the main thread runs it.
   */
  workersFailed(e, signal) {
    if (signal.aborted) return;
    this.reached = null;
    if (e.trap) {
      // A trap of the core in a worker: fresh workers; the page goes back to a valid run.
      this.hooks.failed(e.message, e);
      return;
    }
    for (const slot of this.slots) slot.worker.terminate();
    this.slots = null;
    this.hooks.failed(`The worker run failed (${e.message}); running on the main thread.`);
    return this.runToEnd();
  }

  /** Runs the main-thread Playground to the horizon in slices, keeping the page responsive. */
  async runToEnd() {
    this.pause();
    const signal = this.begin();
    const s = this.state;
    if (s.source !== 'pg') this.followPg();
    // An embed whose worker failed makes its Playground only now.
    s.pg ??= new this.core.Playground(s.scenario);
    const pg = s.pg;
    // What `load` re-ran with `update`, and the time it took, belong to this run.
    const u = this.lastUpdate;
    this.lastUpdate = null;
    const replay = u?.ms ?? 0;
    const t0 = performance.now() - replay;
    this.hooks.started(true);
    let compute = replay;
    this.reached = pg.time();
    try {
      while (!pg.done()) {
        const s0 = performance.now();
        while (!pg.done() && performance.now() - s0 < SLICE_MS) pg.step(500);
        compute += performance.now() - s0;
        this.reached = pg.time();
        this.hooks.progress();
        await yieldToEventLoop();
        if (signal.aborted) return;
      }
      this.pull();
    } catch (e) {
      this.reached = null;
      this.hooks.failed(String(e?.message ?? e), e);
      return;
    }
    this.reached = null;
    const rerun = u && !u.drone ? s.cases.filter((n) => u.cases.includes(n)) : s.cases.slice();
    this.hooks.finished({ t0, compute, steps: pg.stepsTaken(), mode: 'main thread', rerun, drone: !u || u.drone });
  }

  /** Back to the main-thread Playground at t = 0 after a worker run. */
  toPgStart() {
    if (this.state.source === 'pg') return;
    this.followPg();
    this.state.pg.reset();
  }

  pause() {
    this.state.playing = false;
    this.hooks.playing(false);
  }

  /** Plays the main-thread Playground in real time at `speed()` × (from its current time). */
  play(speed) {
    const s = this.state;
    this.begin();
    this.toPgStart();
    if (s.pg.done()) this.reset();
    s.playing = true;
    this.hooks.playing(true);
    let last = null;
    let lastDraw = 0;
    const tick = (ts) => {
      if (!s.playing) return;
      if (last !== null) {
        const wall = Math.min(0.1, (ts - last) / 1000);
        s.pg.step(Math.max(1, Math.round((speed() * wall) / s.scenario.dt)));
      }
      last = ts;
      if (ts - lastDraw > DRAW_MS || s.pg.done()) {
        this.pull();
        this.hooks.frame();
        lastDraw = ts;
      } else {
        this.hooks.progress();
      }
      if (s.pg.done()) {
        this.pause();
        return;
      }
      requestAnimationFrame(tick);
    };
    requestAnimationFrame(tick);
  }

  /** Advances the main-thread Playground by `seconds` of simulated time. */
  step(seconds) {
    this.pause();
    this.begin();
    this.toPgStart();
    this.state.pg.step(Math.max(1, Math.round(seconds / this.state.scenario.dt)));
    this.pull();
    this.hooks.frame();
  }

  /** Back to t = 0 on the main-thread Playground. */
  reset() {
    this.pause();
    this.begin();
    this.state.pg.reset();
    this.followPg();
    this.pull();
    this.hooks.frame();
  }

  /** The main-thread Playground run to the horizon (for the exports). */
  finished() {
    const pg = this.state.pg;
    if (this.state.source !== 'pg' && !pg.done()) pg.runToEnd();
    return pg;
  }
}
