// The drone-family panel: the current scenario flown on drones nobody tuned it for (the core's
// FamilyRunner, as `cloe family`) in a Web Worker (family-worker.js), with progress, the time
// per run, a Stop button, and the core's statistics per case and parameter; with the box
// ticked also each drone's Cramér–Rao bound (as `cloe family --crlb`: the bound's σ % and
// |Θ̃|/σ per parameter), its work counted in the progress and its measured time per drone.
import { renderFamily } from './tables.js';

const $ = (id) => document.getElementById(id);

/** The field of a FamilyRunner argument → its input. */
const INPUTS = { drones: 'family-drones', family_seed: 'family-seed', seeds: 'family-seeds' };
const LABELS = { drones: 'Drones', family_seed: 'Family seed', seeds: 'Noise seeds per drone' };

const secs = (ms) => (ms / 1000).toFixed(1);

/**
 * Wires the family panel: Run family flies `state.scenario` (the one in effect when pressed)
 * on the drones, its worker in `state.familyWorker` while it runs; `state.labels` (θ names)
 * and `state.infos` (case names) label the table.
 * @param {object} state from `createState()`
 */
export function setupFamily(state) {
  $('btn-family').addEventListener('click', () => startFamily(state));
  $('btn-family-stop').addEventListener('click', () => {
    stopFamily(state, `stopped${$('family-progress').value > 0 ? ' (the table shows the runs done)' : ''}`);
    document.body.dataset.family = 'stopped';
  });
}

/** The status line of the panel: `text`, marked as an error with `error`. */
function say(text, error = false) {
  const status = $('family-status');
  status.textContent = text;
  status.classList.toggle('error', error);
}

/** Ends the family run in progress (if any), enables Run again and, given a `text`, says it. */
function stopFamily(state, text, error = false) {
  state.familyWorker?.terminate();
  state.familyWorker = null;
  $('btn-family').disabled = false;
  $('btn-family-stop').disabled = true;
  // A bar still indeterminate (nothing finished) shows 0 once nothing runs.
  if (!$('family-progress').hasAttribute('value')) $('family-progress').value = 0;
  if (text) say(text, error);
}

/** A number input's value: NaN for an empty or non-numeric text (the core names the field). */
function read(id) {
  const t = $(id).value.trim();
  return t === '' ? NaN : Number(t);
}

/**
 * The work of one family run and its measured cost: runs, and with the bound the drones'
 * bounds (a fraction for the one in progress), from the worker's messages.
 */
class FamilyProgress {
  constructor() {
    this.t0 = performance.now();
    /** Runs and bounds to do (from the worker's 'start'). */
    this.total = 0;
    this.bounds = 0;
    /** Runs done and their time (ms); bounds done (fractional) and the time of the finished ones. */
    this.runs = 0;
    this.runMs = 0;
    this.boundsDone = 0;
    this.boundMs = 0;
    /** The time spent so far on the bound in progress (ms). */
    this.current = 0;
  }

  perRun() {
    return this.runs ? this.runMs / this.runs : null;
  }

  perBound() {
    return this.boundsDone > 0 ? (this.boundMs + this.current) / this.boundsDone : null;
  }

  /** Done over all the work, for the progress bar. */
  fraction() {
    return (this.runs + this.boundsDone) / Math.max(1, this.total + this.bounds);
  }

  /** The status line: counts, measured cost per piece, and the time left once both costs are known. */
  describe(prefix = '') {
    const parts = [`${this.runs}/${this.total} runs`];
    if (this.bounds) parts.push(`${Math.floor(this.boundsDone + 1e-9)}/${this.bounds} bounds`);
    const pr = this.perRun();
    const pb = this.perBound();
    if (pr !== null) parts.push(`${secs(pr)} s per run`);
    if (pb !== null) parts.push(`${secs(pb)} s per bound`);
    const runsLeft = this.total - this.runs;
    const boundsLeft = this.bounds - this.boundsDone;
    if ((runsLeft || boundsLeft > 1e-9) && (pr !== null || !runsLeft) && (pb !== null || boundsLeft <= 1e-9)) {
      const left = (pr ?? 0) * runsLeft + (pb ?? 0) * boundsLeft;
      parts.push(`about ${(left / 1000).toFixed(0)} s left`);
    }
    return prefix + parts.join(', ');
  }
}

/** Starts a family run of the current scenario with the panel's arguments in a fresh worker. */
function startFamily(state) {
  stopFamily(state);
  for (const id of Object.values(INPUTS)) $(id).removeAttribute('aria-invalid');
  const args = { drones: read(INPUTS.drones), familySeed: read(INPUTS.family_seed), seeds: read(INPUTS.seeds) };
  const crlb = $('family-crlb').checked;
  const reality = $('family-reality').checked;
  const work = new FamilyProgress();
  let worker;
  try {
    worker = new Worker(new URL('./family-worker.js', import.meta.url), { type: 'module' });
  } catch {
    say('The family needs Web Workers, which this browser does not start.', true);
    return;
  }
  state.familyWorker = worker;
  $('btn-family').disabled = true;
  $('btn-family-stop').disabled = false;
  // Indeterminate until the first piece of work is done (a run is one piece: seconds).
  $('family-progress').removeAttribute('value');
  const status = $('family-status');
  delete document.body.dataset.family;
  delete status.dataset.msPerRun;
  delete status.dataset.msPerBound;
  say('drawing the drones…');
  renderFamily($('family-table'), null, state.labels, state.infos);
  worker.onmessage = ({ data }) => onFamilyMessage(state, work, data);
  worker.onerror = (e) => {
    stopFamily(state, `The family run failed (${e.message}).`, true);
    document.body.dataset.family = 'error';
  };
  worker.postMessage({ scenario: state.scenario, ...args, crlb, reality });
}

/** One message of the family worker (see family-worker.js): progress, the table, the end. */
function onFamilyMessage(state, work, data) {
  const status = $('family-status');
  if (data.type === 'start') {
    work.total = data.total;
    work.bounds = data.bounds;
    say(work.describe() + '…');
  } else if (data.type === 'bound') {
    if (data.done) {
      work.boundMs += data.ms;
      work.current = 0;
    } else {
      work.current = data.ms;
    }
    work.boundsDone = data.boundsDone;
    $('family-progress').value = work.fraction();
    const pb = work.perBound();
    if (pb !== null) status.dataset.msPerBound = String(pb);
    say(work.describe(data.done ? '' : `bound of drone ${data.member}: ${(100 * data.progress).toFixed(0)} %; `));
  } else if (data.type === 'run') {
    work.runMs += data.ms;
    work.runs = data.done;
    $('family-progress').value = work.fraction();
    status.dataset.msPerRun = String(work.perRun());
    say(work.describe());
    renderFamily($('family-table'), data.stats, state.labels, state.infos);
  } else if (data.type === 'done') {
    const bounds = work.bounds ? ` and ${work.bounds} bounds` : '';
    const per = work.bounds ? `, ${secs(work.perBound())} s per bound` : '';
    stopFamily(state, `${work.total} run${work.total === 1 ? '' : 's'}${bounds} in ${secs(performance.now() - work.t0)} s (${secs(work.perRun())} s per run${per})`);
    document.body.dataset.family = 'done';
  } else if (data.type === 'error') {
    const input = INPUTS[data.field];
    if (input) {
      $(input).setAttribute('aria-invalid', 'true');
      stopFamily(state, `${LABELS[data.field]}: ${data.message.replace(/^.*?must/, 'must')}`, true);
    } else {
      stopFamily(state, `The family cannot run this scenario: ${data.message}`, true);
    }
    document.body.dataset.family = 'error';
  }
}
