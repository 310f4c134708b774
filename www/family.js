// The drone-family panel: the current scenario flown on drones nobody tuned it for (the core's
// FamilyRunner, as `cloe family`) in a Web Worker (family-worker.js), with progress, the time
// per run, a Stop button, and the core's statistics per case and parameter.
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
    const t0 = performance.now();
    let total = 0;
    let computeMs = 0;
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
    say('drawing the drones…');
    renderFamily($('family-table'), null, labels, infos);
    worker.onmessage = ({ data }) => {
      if (data.type === 'start') {
        total = data.total;
        say(`0/${total} runs…`);
      } else if (data.type === 'run') {
        computeMs += data.ms;
        const per = computeMs / data.done;
        $('family-progress').value = data.done / data.total;
        const left = (per * (data.total - data.done)) / 1000;
        say(`${data.done}/${data.total} runs, ${(per / 1000).toFixed(1)} s per run${data.done < data.total ? `, about ${left.toFixed(0)} s left` : ''}`);
        status.dataset.msPerRun = String(per);
        renderFamily($('family-table'), data.stats, labels, infos);
      } else if (data.type === 'done') {
        stop(`${total} runs in ${((performance.now() - t0) / 1000).toFixed(1)} s (${(computeMs / total / 1000).toFixed(1)} s per run)`);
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
    worker.postMessage({ scenario: getScenario(), ...args });
  };

  $('btn-family').addEventListener('click', start);
  $('btn-family-stop').addEventListener('click', () => {
    stop(`stopped${$('family-progress').value > 0 ? ' (the table shows the runs done)' : ''}`);
    document.body.dataset.family = 'stopped';
  });
}
