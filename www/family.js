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

/**
 * Wires the family panel. `getScenario()` gives the scenario flown on each drone, `labels`
 * the core's labels (θ names), `infos` caseInfo (case names).
 * @param {{ getScenario: () => object, labels: object, infos: object[] }} opts
 */
export function setupFamily({ getScenario, labels, infos }) {
  let worker = null;
  const status = $('family-status');

  const say = (text, error = false) => {
    status.textContent = text;
    status.classList.toggle('error', error);
  };

  const stop = (text, error = false) => {
    worker?.terminate();
    worker = null;
    $('btn-family').disabled = false;
    $('btn-family-stop').disabled = true;
    if (text) say(text, error);
  };

  /** A number input's value: NaN for an empty or non-numeric text (the core names the field). */
  const read = (id) => {
    const t = $(id).value.trim();
    return t === '' ? NaN : Number(t);
  };

  const start = () => {
    stop();
    for (const id of Object.values(INPUTS)) $(id).removeAttribute('aria-invalid');
    const args = { drones: read(INPUTS.drones), familySeed: read(INPUTS.family_seed), seeds: read(INPUTS.seeds) };
    const crlb = $('family-crlb').checked;
    const t0 = performance.now();
    // Work done and its measured cost: runs, and with the bound the drones' bounds (a
    // fraction for the one in progress).
    const w = { total: 0, bounds: 0, runs: 0, runMs: 0, boundsDone: 0, boundMs: 0, current: 0 };
    const secs = (ms) => (ms / 1000).toFixed(1);
    const perRun = () => (w.runs ? w.runMs / w.runs : null);
    const perBound = () => (w.boundsDone > 0 ? (w.boundMs + w.current) / w.boundsDone : null);
    /** The status line: counts, measured cost per piece, and the time left once both costs are known. */
    const describe = (prefix = '') => {
      const parts = [`${w.runs}/${w.total} runs`];
      if (w.bounds) parts.push(`${Math.floor(w.boundsDone + 1e-9)}/${w.bounds} bounds`);
      const pr = perRun();
      const pb = perBound();
      if (pr !== null) parts.push(`${secs(pr)} s per run`);
      if (pb !== null) parts.push(`${secs(pb)} s per bound`);
      const runsLeft = w.total - w.runs;
      const boundsLeft = w.bounds - w.boundsDone;
      if ((runsLeft || boundsLeft > 1e-9) && (pr !== null || !runsLeft) && (pb !== null || boundsLeft <= 1e-9)) {
        const left = (pr ?? 0) * runsLeft + (pb ?? 0) * boundsLeft;
        parts.push(`about ${(left / 1000).toFixed(0)} s left`);
      }
      return prefix + parts.join(', ');
    };
    const progressed = () => {
      $('family-progress').value = (w.runs + w.boundsDone) / Math.max(1, w.total + w.bounds);
    };
    try {
      worker = new Worker(new URL('./family-worker.js', import.meta.url), { type: 'module' });
    } catch {
      say('The family needs Web Workers, which this browser does not start.', true);
      return;
    }
    $('btn-family').disabled = true;
    $('btn-family-stop').disabled = false;
    $('family-progress').value = 0;
    delete document.body.dataset.family;
    delete status.dataset.msPerRun;
    delete status.dataset.msPerBound;
    say('drawing the drones…');
    renderFamily($('family-table'), null, labels, infos);
    worker.onmessage = ({ data }) => {
      if (data.type === 'start') {
        w.total = data.total;
        w.bounds = data.bounds;
        say(describe() + '…');
      } else if (data.type === 'bound') {
        if (data.done) {
          w.boundMs += data.ms;
          w.current = 0;
        } else {
          w.current = data.ms;
        }
        w.boundsDone = data.boundsDone;
        progressed();
        const pb = perBound();
        if (pb !== null) status.dataset.msPerBound = String(pb);
        say(describe(data.done ? '' : `bound of drone ${data.member}: ${(100 * data.progress).toFixed(0)} %; `));
      } else if (data.type === 'run') {
        w.runMs += data.ms;
        w.runs = data.done;
        progressed();
        status.dataset.msPerRun = String(perRun());
        say(describe());
        renderFamily($('family-table'), data.stats, labels, infos);
      } else if (data.type === 'done') {
        const bounds = w.bounds ? ` and ${w.bounds} bounds` : '';
        const per = w.bounds ? `, ${secs(perBound())} s per bound` : '';
        stop(`${w.total} run${w.total === 1 ? '' : 's'}${bounds} in ${secs(performance.now() - t0)} s (${secs(perRun())} s per run${per})`);
        document.body.dataset.family = 'done';
      } else if (data.type === 'error') {
        const input = INPUTS[data.field];
        if (input) {
          $(input).setAttribute('aria-invalid', 'true');
          stop(`${LABELS[data.field]}: ${data.message.replace(/^.*?must/, 'must')}`, true);
        } else {
          stop(`The family cannot run this scenario: ${data.message}`, true);
        }
        document.body.dataset.family = 'error';
      }
    };
    worker.onerror = (e) => {
      stop(`The family run failed (${e.message}).`, true);
      document.body.dataset.family = 'error';
    };
    worker.postMessage({ scenario: getScenario(), ...args, crlb });
  };

  $('btn-family').addEventListener('click', start);
  $('btn-family-stop').addEventListener('click', () => {
    stop(`stopped${$('family-progress').value > 0 ? ' (the table shows the runs done)' : ''}`);
    document.body.dataset.family = 'stopped';
  });
}
