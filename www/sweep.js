// The seed-sweep panel: runs the current scenario over several seeds in a Web Worker
// (sweep-worker.js) with a progress bar and a Stop button, and shows the core's statistics.
import { renderSweep } from './tables.js';

const $ = (id) => document.getElementById(id);

/**
 * Wires the sweep panel: it sweeps `state.scenario` (the one in effect when Run sweep is
 * pressed), its worker in `state.sweepWorker` while it runs; `state.labels` names the θ.
 * @param {object} state from `createState()`
 */
export function setupSweep(state) {
  const stop = (status) => {
    state.sweepWorker?.terminate();
    state.sweepWorker = null;
    $('btn-sweep').disabled = false;
    $('btn-sweep-stop').disabled = true;
    if (status) $('sweep-status').textContent = status;
  };

  const start = () => {
    stop();
    const n = Math.round(Number($('sweep-n').value));
    const first = Math.round(Number($('sweep-first').value));
    if (!Number.isFinite(n) || n < 2 || n > 50 || !Number.isFinite(first) || first < 0 || first + n > 2 ** 53) {
      $('sweep-status').textContent = 'Seeds must be an integer in [2, 50], the first seed an integer ≥ 0.';
      return;
    }
    const seeds = Array.from({ length: n }, (_, i) => first + i);
    let done = 0;
    /** case → seed → the time it diverged (s), from each seed's report. */
    const divergences = {};
    const t0 = performance.now();
    const { labels } = state;
    const worker = new Worker(new URL('./sweep-worker.js', import.meta.url), { type: 'module' });
    state.sweepWorker = worker;
    $('btn-sweep').disabled = true;
    $('btn-sweep-stop').disabled = false;
    $('sweep-progress').value = 0;
    $('sweep-status').textContent = `running ${n} seeds…`;
    renderSweep($('sweep-table'), null, labels);
    worker.onmessage = ({ data }) => {
      if (data.type === 'seed') {
        done += 1;
        for (const c of data.report?.cases ?? []) if (c.diverged) (divergences[c.case] ??= {})[data.seed] = c.divergence.time;
        $('sweep-progress').value = done / n;
        $('sweep-status').textContent = `${done}/${n} seeds`;
        renderSweep($('sweep-table'), data.stats, labels, divergences);
      } else if (data.type === 'done') {
        stop(`${n} seeds in ${((performance.now() - t0) / 1000).toFixed(1)} s`);
        document.body.dataset.sweep = 'done';
      } else if (data.type === 'error') {
        stop(`sweep failed: ${data.message}`);
      }
    };
    worker.onerror = (e) => stop(`sweep failed: ${e.message}`);
    worker.postMessage({ scenario: state.scenario, seeds });
  };

  $('btn-sweep').addEventListener('click', start);
  $('btn-sweep-stop').addEventListener('click', () => stop('stopped'));
}
