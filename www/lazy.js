// An embed waits its turn: until its frame is within about one viewport of being visible it
// shows a light first frame (a title and the scenario's name) and computes nothing — no
// WebAssembly fetched, no worker started. Once running, playback pauses while the frame is
// far from view or the page is hidden, and resumes when it is back.
//
// Browsers apply an IntersectionObserver's rootMargin only to frames of the top page's
// origin: a cross-origin embed starts when it comes into view (and the snippet's
// loading="lazy" defers even its load until it nears the viewport).

/** How far ahead of the viewport an embed wakes up (same-origin frames only, see above). */
const AHEAD = '100% 0px 100% 0px';

/**
 * Tells the page around the frame each state the embed goes through: a message
 * `{ type: 'cloe-drone:state', state }` to `window.parent` whenever `body[data-state]`
 * changes (`waiting`, `running`, `done`, `stopped`, `error`), the first with the state it has
 * now. Docs tooling and tests can follow an embed without reaching into its frame (for a
 * frame of another origin they could not). The message holds the state only, so any origin
 * may receive it.
 */
export function tellParent() {
  if (window.parent === window) return;
  let last = null;
  const post = () => {
    const state = document.body.dataset.state ?? null;
    if (state === last) return;
    last = state;
    window.parent.postMessage({ type: 'cloe-drone:state', state }, '*');
  };
  new MutationObserver(post).observe(document.body, { attributes: true, attributeFilter: ['data-state'] });
  post();
}

/**
 * Shows the light first frame: `body[data-state="waiting"]` and the cover's title and
 * scenario name (text only).
 * @param {string} name the preset's name, or a phrase for a custom scenario
 */
export function showWaiting(name) {
  document.body.classList.add('embed');
  document.body.dataset.state = 'waiting';
  const cover = document.getElementById('embed-cover');
  cover.querySelector('.cover-scenario').textContent = name;
  cover.hidden = false;
}

/** Hides the cover once the embed runs, and lays out the rest of the page (boot.js). */
export function hideCover() {
  document.getElementById('embed-cover').hidden = true;
  document.documentElement.classList.remove('embed-boot');
}

/**
 * Resolves once `el` is within about one viewport of being visible, or on a click of the
 * cover's start button. At once where IntersectionObserver is missing.
 * @param {Element} el
 */
export function whenNear(el) {
  return new Promise((resolve) => {
    if (typeof IntersectionObserver === 'undefined') {
      resolve();
      return;
    }
    const io = new IntersectionObserver((entries) => {
      if (!entries.some((e) => e.isIntersecting)) return;
      io.disconnect();
      resolve();
    }, { rootMargin: AHEAD });
    io.observe(el);
    document.getElementById('embed-cover').querySelector('button').addEventListener('click', () => {
      io.disconnect();
      resolve();
    }, { once: true });
  });
}

/**
 * Calls `away(true)` when `el` leaves the neighbourhood of the viewport or the page is
 * hidden, `away(false)` when both are back.
 * @param {Element} el
 * @param {(away: boolean) => void} away
 */
export function watchAway(el, away) {
  let near = true;
  let last = false;
  const tell = () => {
    const now = !near || document.visibilityState === 'hidden';
    if (now !== last) away((last = now));
  };
  if (typeof IntersectionObserver !== 'undefined') {
    new IntersectionObserver((entries) => {
      near = entries[entries.length - 1].isIntersecting;
      tell();
    }, { rootMargin: AHEAD }).observe(el);
  }
  document.addEventListener('visibilitychange', tell);
}
