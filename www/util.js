// Small helpers shared by the page's modules and its workers. No DOM, no wasm: importable in
// a module worker (`new Worker(url, { type: 'module' })`) and in Node for the unit tests.

/** Whether `v` is a plain JSON object (not null, not an array). */
export const isObject = (v) => v !== null && typeof v === 'object' && !Array.isArray(v);

let channel = null;
const waiting = [];

/**
 * Resolves once the event loop has handled what was queued before it (on the page: input and
 * paint; in a worker: its messages, e.g. a cancel or a newer request). A task posted through a
 * MessageChannel, not setTimeout, which browsers delay by ≥ 4 ms when nested. The channel is
 * made on first use, so importing this module starts nothing.
 * @returns {Promise<void>}
 */
export function yieldToEventLoop() {
  if (!channel) {
    channel = new MessageChannel();
    channel.port1.onmessage = () => waiting.shift()?.();
  }
  return new Promise((r) => { waiting.push(r); channel.port2.postMessage(0); });
}

/**
 * The message loop of a worker serving cancellable requests (bound-worker.js,
 * refine-worker.js): `{ type: 'init', module }` loads the page's compiled core with `load`
 * (no second compilation), `{ type: 'cancel', id }` stops request `id` (no reply), any other
 * message is request `data.id`, a newer one superseding it: `serve(data, live)` once the
 * core is loaded, `live()` whether it is still the one being served (check it between chunks
 * of work, after a `yieldToEventLoop()`).
 */
export function serveRequests(load, serve) {
  let ready = null;
  let current = null;
  self.onmessage = async ({ data }) => {
    if (data.type === 'init') {
      ready = load(data.module);
      return;
    }
    if (data.type === 'cancel') {
      if (current === data.id) current = null;
      return;
    }
    current = data.id;
    await (ready ??= load());
    await serve(data, () => current === data.id);
  };
}

/**
 * A module Web Worker of `url` serving `serveRequests`' protocol, given the page's compiled
 * core `module` (if any) by an `init` message, its replies to `reply(data)`; on an error it is
 * terminated and `failed(message)` is called (`message` '' if the event has none). Null if
 * this browser cannot start one.
 */
export function spawnWorker(url, module, reply, failed) {
  let worker;
  try {
    worker = new Worker(url, { type: 'module' });
  } catch {
    return null;
  }
  if (module) worker.postMessage({ type: 'init', module });
  worker.onmessage = ({ data }) => reply(data);
  worker.onerror = (e) => {
    worker.terminate();
    failed(e.message || '');
  };
  return worker;
}
