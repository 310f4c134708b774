// Recovery from a trap of the WebAssembly core (a panic, out of memory: its instance may be
// unusable afterwards): a message, fresh workers, and back to the last scenario that ran to its
// horizon (or the paper's preset), so the page stays usable. `page` is `{ state, runner,
// apply, recover }` (app.js).
import * as core from './core.js';
import * as views from './views.js';

/**
 * After a trap `e` of the core: says so, drops the main-thread Playground, respawns the
 * workers and applies the last scenario that ran to the end; from the third trap in a row
 * the paper's preset instead, and after the fifth it stops trying and asks for a reload.
 */
export function recover(page, e) {
  const { state, runner } = page;
  const text = String(e?.message ?? e).split('\n')[0];
  state.traps++;
  state.messages.core = `The WebAssembly core stopped with an internal error (${text}) on this scenario; the page went back to the last valid run. Please report the link if it is reproducible.`;
  if (state.traps > 5) {
    // Even the defaults trap: stop trying, say so.
    state.messages.core += ' The core keeps failing: reload the page.';
    views.renderMessages(state);
    return;
  }
  // The trapped Playground may hold a borrow: drop it rather than call into it again.
  state.pg = null;
  runner.respawnWorkers();
  const back = state.traps < 3 && state.lastGood ? state.lastGood : core.preset('paper');
  state.lastGood = null;
  page.apply(back, { keepCoreMessage: true });
  views.renderMessages(state);
}

/** Any trap of the core that escaped a handler (a rejected promise, an uncaught error) is recovered from instead of leaving a dead page. */
export function recoverEscapedTraps(page) {
  window.addEventListener('unhandledrejection', (e) => {
    if (!core.isTrap(e.reason)) return;
    e.preventDefault();
    page.recover(e.reason);
  });
  window.addEventListener('error', (e) => {
    if (!core.isTrap(e.error ?? e.message)) return;
    e.preventDefault();
    page.recover(e.error ?? e.message);
  });
}
