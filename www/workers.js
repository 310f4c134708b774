// One module worker running run-worker.js, with the page's mirror of its results (see
// `applyReply` in runner.js); a superseded run is abandoned by terminating the worker and
// starting a fresh one.

class Aborted extends Error {
  constructor() {
    super('superseded');
    this.name = 'AbortError';
  }
}

/** One module worker running `run-worker.js`, with the page's mirror of its results. */
export class WorkerSlot {
  /** @param {WebAssembly.Module} module the compiled core, shared with the page */
  constructor(module) {
    this.module = module;
    this.mirror = null;
    /** Bytes of the worker's WebAssembly memory at its last reply (0 before). */
    this.memory = 0;
    this.spawn();
  }

  spawn() {
    this.worker = new Worker(new URL('./run-worker.js', import.meta.url), { type: 'module' });
    this.worker.postMessage({ type: 'init', module: this.module });
  }

  /** Abandons whatever the worker is doing: a fresh worker, with no results. */
  respawn() {
    this.worker.terminate();
    this.mirror = null;
    this.memory = 0;
    this.spawn();
  }

  clear() {
    this.mirror = null;
    this.worker.postMessage({ type: 'clear' });
  }

  /**
   * Posts one run; resolves with the reply, rejects on error or when `signal` aborts.
   * `onProgress({ progress, time })` follows the run.
   */
  run(message, signal, onProgress) {
    return new Promise((resolve, reject) => {
      const worker = this.worker;
      const done = () => {
        worker.removeEventListener('message', onMessage);
        worker.removeEventListener('error', onError);
        signal.removeEventListener('abort', onAbort);
      };
      const onMessage = ({ data }) => {
        if (data.progress !== undefined) {
          onProgress(data);
          return;
        }
        done();
        if (data.error) {
          reject(Object.assign(new Error(data.error), { trap: !!data.trap }));
          return;
        }
        this.memory = data.memory ?? 0;
        resolve(data);
      };
      const onError = (e) => {
        done();
        // An uncaught error in the worker is a trap of its core (its errors are caught).
        reject(Object.assign(new Error(e.message || 'worker error'), { trap: /RuntimeError|unreachable|memory/i.test(e.message ?? '') }));
      };
      const onAbort = () => {
        done();
        this.respawn();
        reject(new Aborted());
      };
      worker.addEventListener('message', onMessage);
      worker.addEventListener('error', onError);
      signal.addEventListener('abort', onAbort);
      worker.postMessage(message);
    });
  }
}
