// Each plot as a PNG image at twice its size on screen (loaded on the first download). A
// chart is drawn again off screen by a second instance of uPlot, made while the device pixel
// ratio reads 2 (uPlot reads it once, when its module loads), with its title above and its
// legend below; the 3-D path is redrawn at a pixel ratio of 2.

/** The image's scale against the screen's CSS pixels. */
const SCALE = 2;

/** Runs `f` while `window.devicePixelRatio` reads `ratio`, then restores it. */
async function atRatio(ratio, f) {
  const own = Object.getOwnPropertyDescriptor(window, 'devicePixelRatio');
  Object.defineProperty(window, 'devicePixelRatio', { configurable: true, get: () => ratio });
  try {
    return await f();
  } finally {
    if (own) Object.defineProperty(window, 'devicePixelRatio', own);
    else delete window.devicePixelRatio;
  }
}

let uPlotAt2 = null;

/** uPlot drawing at `SCALE` device pixels per CSS pixel: a module instance of its own. */
function scaledUPlot() {
  uPlotAt2 ??= atRatio(SCALE, () => import(`./vendor/uPlot.esm.js?pixel-ratio=${SCALE}`)).then((m) => m.default);
  return uPlotAt2;
}

/** Saves `blob` as the file `name`. */
function save(name, blob) {
  const a = document.createElement('a');
  a.href = URL.createObjectURL(blob);
  a.download = name;
  document.body.appendChild(a);
  a.click();
  setTimeout(() => { URL.revokeObjectURL(a.href); a.remove(); }, 0);
}

/** A file name from a plot's title: "theta-1-1-m.png". */
const fileName = (title) => `cloe-${title.replace(/θ/g, 'theta').normalize('NFKD').replace(/[^\w]+/g, '-').replace(/^-|-$/g, '').toLowerCase() || 'plot'}.png`;

const css = (name, fallback) => getComputedStyle(document.documentElement).getPropertyValue(name).trim() || fallback;

/**
 * The PNG of `plot` (a TimePlot, plots.js) titled `title`: the chart as on screen (shown
 * series, zoom) at `SCALE`×, its title above, one legend entry per shown series below
 * (its value at the end of the run, or when its case diverged, as the legend on screen).
 * @returns {Promise<Blob>}
 */
export async function plotPng(plot, title) {
  const UPlot = await scaledUPlot();
  const u = plot.u;
  const box = document.createElement('div');
  box.style.cssText = 'position: fixed; left: -10000px; top: 0;';
  document.body.appendChild(box);
  const series = plot.opts.series.map((s, i) => ({ ...s, show: u.series[i].show }));
  const x = u.scales.x;
  const scales = { ...plot.opts.scales, x: { ...plot.opts.scales.x, min: x.min, max: x.max } };
  const chart = new UPlot({ ...plot.opts, title: undefined, width: u.width, height: u.height, legend: { show: false }, cursor: { show: false }, series, scales }, u.data, box);
  // uPlot sizes and draws in a microtask after it is made.
  await new Promise((resolve) => setTimeout(resolve, 0));
  const src = box.querySelector('canvas');
  const shown = series.map((s, i) => ({ s, i })).filter(({ s, i }) => i > 0 && s.show !== false);
  const head = 30;
  const line = 20;
  const perRow = Math.max(1, Math.floor(u.width / 190));
  const foot = 8 + line * Math.ceil(shown.length / perRow);
  const out = document.createElement('canvas');
  out.width = src.width;
  out.height = src.height + SCALE * (head + foot);
  const ctx = out.getContext('2d');
  ctx.fillStyle = css('--panel', '#ffffff');
  ctx.fillRect(0, 0, out.width, out.height);
  ctx.drawImage(src, 0, SCALE * head);
  ctx.scale(SCALE, SCALE);
  ctx.fillStyle = css('--fg', '#1f2328');
  ctx.textAlign = 'center';
  ctx.textBaseline = 'middle';
  ctx.font = '600 14px system-ui, sans-serif';
  ctx.fillText(title, u.width / 2, head / 2);
  ctx.textAlign = 'left';
  ctx.font = '12px system-ui, sans-serif';
  const y0 = head + src.height / SCALE + 4 + line / 2;
  shown.forEach(({ s, i }, n) => {
    const px = 10 + (n % perRow) * 190;
    const py = y0 + Math.floor(n / perRow) * line;
    ctx.strokeStyle = s.stroke;
    ctx.lineWidth = 2;
    ctx.setLineDash(s.dash ?? []);
    ctx.beginPath();
    ctx.moveTo(px, py);
    ctx.lineTo(px + 22, py);
    ctx.stroke();
    ctx.setLineDash([]);
    ctx.fillText(`${s.label}: ${s.value(u, null, i, null)}`, px + 28, py);
  });
  chart.destroy();
  box.remove();
  return new Promise((resolve) => out.toBlob(resolve, 'image/png'));
}

/** Downloads `plot` (titled `title`) as a PNG image. */
export async function savePlot(plot, title) {
  save(fileName(title), await plotPng(plot, title));
}

/** Downloads the 3-D path (path3d.js `Path3D`) as a PNG image, redrawn at `SCALE`×. */
export async function savePath(path) {
  const blob = await atRatio(SCALE, () => {
    path.resize();
    return new Promise((resolve) => path.canvas.toBlob(resolve, 'image/png'));
  });
  path.resize();
  save('cloe-flight-path.png', blob);
}
