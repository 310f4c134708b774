// 3-D flight path drawn directly on a canvas: orthographic projection, a box with ticked
// axes in metres, drag (or arrow keys) to rotate.

import { theme } from './theme.js';

const DEG = Math.PI / 180;

function niceStep(span, target = 5) {
  const raw = span / target;
  const p = Math.pow(10, Math.floor(Math.log10(raw)));
  const m = raw / p;
  return (m < 1.5 ? 1 : m < 3.5 ? 2 : m < 7.5 ? 5 : 10) * p;
}

export class Path3D {
  constructor(canvas) {
    this.canvas = canvas;
    this.az = -50 * DEG;
    this.el = 25 * DEG;
    this.data = null;
    // A mouse or pen drag rotates; on a touch screen one finger scrolls the page (CSS
    // touch-action: pan-x pan-y) and two fingers rotate (their midpoint's movement).
    let drag = null;
    const touches = new Map();
    const mid = () => {
      const ps = [...touches.values()];
      return { x: ps.reduce((a, p) => a + p.x, 0) / ps.length, y: ps.reduce((a, p) => a + p.y, 0) / ps.length };
    };
    const start = (x, y) => { drag = { x, y, az: this.az, el: this.el }; };
    canvas.addEventListener('pointerdown', (e) => {
      if (e.pointerType === 'touch') {
        touches.set(e.pointerId, { x: e.clientX, y: e.clientY });
        if (touches.size === 2) {
          const m = mid();
          start(m.x, m.y);
        }
        return;
      }
      start(e.clientX, e.clientY);
      canvas.setPointerCapture(e.pointerId);
    });
    canvas.addEventListener('pointermove', (e) => {
      let p = { x: e.clientX, y: e.clientY };
      if (e.pointerType === 'touch') {
        if (!touches.has(e.pointerId)) return;
        touches.set(e.pointerId, p);
        if (touches.size !== 2) return;
        p = mid();
      }
      if (!drag) return;
      this.az = drag.az - (p.x - drag.x) * 0.01;
      this.el = Math.max(-89 * DEG, Math.min(89 * DEG, drag.el + (p.y - drag.y) * 0.01));
      this.draw();
    });
    const end = (e) => {
      touches.delete(e.pointerId);
      if (e.pointerType !== 'touch' || touches.size < 2) drag = null;
    };
    canvas.addEventListener('pointerup', end);
    canvas.addEventListener('pointercancel', end);
    canvas.addEventListener('keydown', (e) => {
      const k = { ArrowLeft: [-5, 0], ArrowRight: [5, 0], ArrowUp: [0, 5], ArrowDown: [0, -5] }[e.key];
      if (!k) return;
      e.preventDefault();
      this.az += k[0] * DEG;
      this.el = Math.max(-89 * DEG, Math.min(89 * DEG, this.el + k[1] * DEG));
      this.draw();
    });
  }

  /**
   * `paths` = [{ label, color, xs, ys, zs, width?, dash?, dots?, box?, ends?, marker? }],
   * drawn in order; the paths with `box` set the box (all of them if none has), the others are
   * clipped to it (a diverged case does not rescale it); `ends` marks start (ring) and end
   * (dot); the last point is marked by a dot, or by a ring with `marker: 'ring'` (a forecast's end).
   */
  setData(paths) {
    this.data = paths;
    this.draw();
  }

  /** Looks from azimuth `az` and elevation `el` (degrees): `(0, 89)` is the top view. */
  look(az, el) {
    this.az = az * DEG;
    this.el = el * DEG;
    this.draw();
  }

  /** Fits the canvas to its width, `height` px tall if given (an embed's fit, embed.js). */
  resize(height = null) {
    const dpr = window.devicePixelRatio || 1;
    const w = Math.max(240, this.canvas.clientWidth || 480);
    let h = height ?? Math.round(Math.min(480, Math.max(260, w * 0.62)));
    // In an embed the path fits the frame below it (transport bar and key above).
    if (height === null && document.body.classList.contains('embed')) h = Math.max(200, Math.min(h, window.innerHeight - this.canvas.getBoundingClientRect().top - window.scrollY - 12));
    // On a wide full page the first time plot (below the path) shows on the first screen too.
    else if (height === null && window.innerWidth > 820) h = Math.max(260, Math.min(h, window.innerHeight - this.canvas.getBoundingClientRect().top - window.scrollY - 180));
    this.canvas.width = Math.round(w * dpr);
    this.canvas.height = Math.round(h * dpr);
    this.canvas.style.height = h + 'px';
    this.draw();
  }

  bounds() {
    const b = [[Infinity, -Infinity], [Infinity, -Infinity], [Infinity, -Infinity]];
    const boxed = this.data.some((p) => p.box) ? this.data.filter((p) => p.box) : this.data;
    for (const p of boxed) {
      [p.xs, p.ys, p.zs].forEach((arr, i) => {
        for (const v of arr) {
          if (v == null || !Number.isFinite(v)) continue;
          if (v < b[i][0]) b[i][0] = v;
          if (v > b[i][1]) b[i][1] = v;
        }
      });
    }
    for (const r of b) {
      if (!Number.isFinite(r[0])) { r[0] = -1; r[1] = 1; }
      if (r[1] - r[0] < 0.5) { const c = (r[0] + r[1]) / 2; r[0] = c - 0.25; r[1] = c + 0.25; }
    }
    return b;
  }

  draw() {
    const c = this.canvas;
    const ctx = c.getContext('2d');
    const dpr = window.devicePixelRatio || 1;
    const W = c.width / dpr;
    const H = c.height / dpr;
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    ctx.clearRect(0, 0, W, H);
    const colors = theme();
    ctx.fillStyle = colors.panel;
    ctx.fillRect(0, 0, W, H);
    if (!this.data || !this.data.length) return;
    const b = this.bounds();
    const view = projection(b, this.az, this.el, W, H);
    drawBox(ctx, b, view.proj, colors.line);
    drawAxes(ctx, b, view.proj, colors.muted);
    for (const path of this.data) drawCurve(ctx, path, view);
  }
}

/**
 * The orthographic projection of the box `b` (`bounds()`) seen from azimuth `az` and
 * elevation `el` (radians) onto a `W`×`H` canvas: `proj(x, y, z)` → `[u, v]` canvas
 * coordinates (the projected box fills the canvas, with margins for the tick and axis
 * labels), and `inside(x, y, z)`: whether a point lies within the box widened by a fifth of
 * it on each side (a diverged tail beyond is clipped).
 */
function projection(b, az, el, W, H) {
  const ctr = b.map((r) => (r[0] + r[1]) / 2);
  const half = Math.max(...b.map((r) => (r[1] - r[0]) / 2));
  const ca = Math.cos(az), sa = Math.sin(az);
  const ce = Math.cos(el), se = Math.sin(el);
  // Clip what leaves the box by more than a fifth of it (a diverged tail).
  const pad = b.map((r) => (r[1] - r[0]) * 0.2);
  const inside = (x, y, z) => [x, y, z].every((v, i) => v >= b[i][0] - pad[i] && v <= b[i][1] + pad[i]);
  const view = (x, y, z) => {
    const X = x - ctr[0], Y = y - ctr[1], Z = z - ctr[2];
    return [ca * X - sa * Y, Z * ce - (sa * X + ca * Y) * se];
  };
  // The projected box fills the canvas (margins for the tick and axis labels).
  const ext = [[Infinity, -Infinity], [Infinity, -Infinity]];
  for (const x of b[0]) for (const y of b[1]) for (const z of b[2]) {
    view(x, y, z).forEach((v, i) => { ext[i][0] = Math.min(ext[i][0], v); ext[i][1] = Math.max(ext[i][1], v); });
  }
  const scale = Math.min((W - 90) / Math.max(1e-9, ext[0][1] - ext[0][0]), (H - 70) / Math.max(1e-9, ext[1][1] - ext[1][0]), (Math.min(W, H) * 0.6) / half);
  const mid = [(ext[0][0] + ext[0][1]) / 2, (ext[1][0] + ext[1][1]) / 2];
  const proj = (x, y, z) => {
    const [u, sy] = view(x, y, z);
    return [W / 2 + (u - mid[0]) * scale, H / 2 - (sy - mid[1]) * scale];
  };
  return { proj, inside };
}

/** The twelve edges of the box `b`. */
function drawBox(ctx, b, proj, color) {
  ctx.strokeStyle = color;
  ctx.lineWidth = 1;
  const corners = [];
  for (const i of [0, 1]) for (const j of [0, 1]) for (const k of [0, 1]) corners.push([b[0][i], b[1][j], b[2][k]]);
  const edges = [[0, 1], [0, 2], [0, 4], [1, 3], [1, 5], [2, 3], [2, 6], [3, 7], [4, 5], [4, 6], [5, 7], [6, 7]];
  ctx.beginPath();
  for (const [a, e] of edges) {
    const p = proj(...corners[a]), q = proj(...corners[e]);
    ctx.moveTo(p[0], p[1]);
    ctx.lineTo(q[0], q[1]);
  }
  ctx.stroke();
}

/** Ticks in metres along the three edges that meet at the box's lowest corner, and the axis names. */
function drawAxes(ctx, b, proj, color) {
  ctx.fillStyle = color;
  ctx.font = '11px system-ui, sans-serif';
  const names = ['x', 'y', 'z'];
  for (let axis = 0; axis < 3; axis++) {
    const [lo, hi] = b[axis];
    const step = niceStep(hi - lo, 4);
    const base = [b[0][0], b[1][0], b[2][0]];
    for (let v = Math.ceil(lo / step) * step; v <= hi + 1e-9; v += step) {
      // The three axes meet at the corner: only x labels its first tick there.
      if (axis > 0 && v - lo < step * 0.5) continue;
      const pt = base.slice();
      pt[axis] = v;
      const p = proj(...pt);
      ctx.fillRect(p[0] - 1.5, p[1] - 1.5, 3, 3);
      ctx.fillText(`${+v.toFixed(6)}`, p[0] + 4, p[1] + 12);
    }
    const end = [b[0][0], b[1][0], b[2][0]];
    end[axis] = hi + (hi - lo) * 0.12;
    const p = proj(...end);
    ctx.font = 'bold 12px system-ui, sans-serif';
    ctx.fillText(`${names[axis]} (m)`, p[0] - 10, p[1]);
    ctx.font = '11px system-ui, sans-serif';
  }
}

/** One path of `setData`: dots, or a line clipped to the box with its start and current-position marks. */
function drawCurve(ctx, path, { proj, inside }) {
  const { xs, ys, zs } = path;
  if (path.dots) {
    ctx.fillStyle = path.color;
    for (let i = 0; i < xs.length; i += path.dots) {
      if (xs[i] == null) continue;
      const p = proj(xs[i], ys[i], zs[i]);
      ctx.fillRect(p[0] - 1, p[1] - 1, 2, 2);
    }
    return;
  }
  ctx.strokeStyle = path.color;
  ctx.lineWidth = path.width ?? 1.5;
  ctx.setLineDash(path.dash ?? []);
  ctx.beginPath();
  let pen = false;
  for (let i = 0; i < xs.length; i++) {
    if (xs[i] == null || !inside(xs[i], ys[i], zs[i])) { pen = false; continue; }
    const p = proj(xs[i], ys[i], zs[i]);
    if (pen) ctx.lineTo(p[0], p[1]); else ctx.moveTo(p[0], p[1]);
    pen = true;
  }
  ctx.stroke();
  ctx.setLineDash([]);
  if (path.ends && xs.length && xs[0] != null) drawStart(ctx, path, proj);
  drawCurrent(ctx, path, { proj, inside });
}

/** The start of a path with `ends`: a ring and the word "start". */
function drawStart(ctx, path, proj) {
  const p0 = proj(path.xs[0], path.ys[0], path.zs[0]);
  ctx.lineWidth = 2;
  ctx.beginPath();
  ctx.arc(p0[0], p0[1], 5, 0, 2 * Math.PI);
  ctx.stroke();
  ctx.fillStyle = path.color;
  ctx.fillText('start', p0[0] + 7, p0[1] - 4);
}

/** The current position (the last point inside the box): a dot, or a ring for `marker: 'ring'` (a forecast's end). */
function drawCurrent(ctx, path, { proj, inside }) {
  const { xs, ys, zs } = path;
  for (let i = xs.length - 1; i >= 0; i--) {
    if (xs[i] == null || !inside(xs[i], ys[i], zs[i])) continue;
    const p = proj(xs[i], ys[i], zs[i]);
    ctx.beginPath();
    ctx.arc(p[0], p[1], 3.5, 0, 2 * Math.PI);
    if (path.marker === 'ring') {
      ctx.strokeStyle = path.color;
      ctx.lineWidth = 1.5;
      ctx.stroke();
    } else {
      ctx.fillStyle = path.color;
      ctx.fill();
    }
    break;
  }
}
