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
