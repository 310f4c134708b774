// An embed's playback: the run is computed once, to the horizon, in a worker; Play, Reset,
// Run to end and the `t=` start then move a playhead over that history (nothing is computed
// again on the page's thread). `storeUntil` is pure (Node unit tests).

/** Redraw period while playing (ms). */
const DRAW_MS = 100;

/**
 * The part of `store` (state.js `emptyStore`) up to the playhead `time` (s): every series cut
 * to the samples with t ≤ time (a case's series may be shorter: it stopped). Forecast paths
 * are kept whole (`forecastAt` picks the one issued by the playhead).
 * @param {object} store
 * @param {number} time
 */
export function storeUntil(store, time) {
  let n = 0;
  while (n < store.n && store.t[n] <= time + 1e-9) n++;
  if (n === store.n) return store;
  const cut = (a) => (a.length > n ? a.slice(0, n) : a);
  return {
    n,
    t: cut(store.t),
    q: store.q.map(cut),
    y: store.y.map(cut),
    thetaTrue: store.thetaTrue.map(cut),
    w: store.w.map((c) => c.map(cut)),
    thetaHat: store.thetaHat.map((c) => c.map(cut)),
    theory: store.theory.map((c) => Object.fromEntries(Object.entries(c).map(([k, v]) => [k, cut(v)]))),
    forecastPaths: store.forecastPaths,
  };
}

/**
 * The playhead over a finished run. `show(time)` draws the run up to `time`; `playing(on)`
 * shows the play button's state; `speed()` is the playback speed (simulated s per wall s).
 */
export class Playback {
  constructor({ show, playing, speed }) {
    this.show = show;
    this.playingHook = playing;
    this.speed = speed;
    /** The finished run's full history and horizon, or null while none. */
    this.full = null;
    this.horizon = 0;
    this.time = 0;
    this.on = false;
    /** Play as soon as a run is there (autoplay, or Play pressed while it computes). */
    this.pending = false;
  }

  /**
   * A finished run: shows it up to `time` (default: its end; `drawn`: it is on display
   * already) and plays if asked to.
   */
  load(full, horizon, time = horizon, { drawn = false } = {}) {
    this.full = full;
    this.horizon = horizon;
    if (drawn) this.time = Math.min(horizon, Math.max(0, time));
    else this.seek(time);
    if (this.pending) this.play();
  }

  /** Forgets the run (a new one is computing); a pending play stays pending. */
  clear() {
    if (this.on) {
      this.on = false;
      this.playingHook(false);
    }
    this.full = null;
  }

  seek(time) {
    this.time = Math.min(this.horizon, Math.max(0, time));
    if (this.full) this.show(this.time);
  }

  toggle() {
    if (this.on) this.pause();
    else this.play();
  }

  play() {
    if (!this.full) {
      this.pending = true;
      return;
    }
    this.pending = false;
    if (this.time >= this.horizon) this.seek(0);
    this.on = true;
    this.playingHook(true);
    let last = null;
    let lastDraw = 0;
    const tick = (ts) => {
      if (!this.on) return;
      if (last !== null) this.time = Math.min(this.horizon, this.time + (this.speed() * Math.min(0.1, (ts - last) / 1000)));
      last = ts;
      if (ts - lastDraw > DRAW_MS || this.time >= this.horizon) {
        this.show(this.time);
        lastDraw = ts;
      }
      if (this.time >= this.horizon) {
        this.pause();
        return;
      }
      requestAnimationFrame(tick);
    };
    requestAnimationFrame(tick);
  }

  pause() {
    this.pending = false;
    if (!this.on) return;
    this.on = false;
    this.playingHook(false);
  }
}
