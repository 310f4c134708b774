// End-to-end tests of the page as a reader meets it, in Debian's headless Chromium: a plot
// at first sight with a one-paragraph introduction, Table II readable without sideways
// scrolling with its legend and units, divergence said everywhere, the phone layout, and the
// things users of such a page expect (defaults, PNG downloads, dark theme, run times).
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { execFileSync } from 'node:child_process';
import { root, startServer, launchBrowser } from './harness.mjs';

const shots = path.join(root, 'target', 'e2e');
fs.mkdirSync(shots, { recursive: true });

let server;
let origin;
let browser;

before(async () => {
  let port;
  ({ server, port } = await startServer());
  origin = `http://127.0.0.1:${port}/`;
  browser = await launchBrowser();
});

after(async () => {
  await browser?.close();
  server?.kill();
});

/** Opens `url` (relative to the site) in a fresh page; collects console errors. */
async function open(url, { viewport = { width: 1400, height: 900 }, colorScheme = 'light' } = {}) {
  const page = await browser.newPage({ viewport, colorScheme });
  const problems = [];
  page.on('console', (m) => { if (m.type() === 'error' || m.type() === 'warning') problems.push(`console ${m.type()}: ${m.text()}`); });
  page.on('pageerror', (e) => problems.push(`page error: ${e.message}`));
  await page.goto(origin + url);
  await waitDone(page);
  return { page, problems };
}

async function waitDone(page) {
  await page.waitForTimeout(50);
  await page.waitForFunction(() => document.body.dataset.state === 'done' && !document.querySelector('#progress.busy'), null, { timeout: 60000 });
}

const top = (page, sel) => page.evaluate((s) => document.querySelector(s).getBoundingClientRect().top, sel);

test('first sight at 1400×900: the 3-D path and a time plot on the first screen, a one-paragraph introduction, the documentation', async () => {
  const { page, problems } = await open('');
  assert.ok(await top(page, '#path3d') < 900, `3-D canvas top ${await top(page, '#path3d')}`);
  const plotTop = await page.evaluate(() => Math.min(...[...document.querySelectorAll('#views .plot canvas')].map((c) => c.getBoundingClientRect().top)));
  assert.ok(plotTop < 900 - 60, `first time plot's canvas top ${plotTop} px: not on the first screen`);
  // The introduction: one paragraph naming the paper in full and what to try first; the
  // details behind "more", closed.
  const intro = await page.textContent('#intro-text');
  assert.match(intro, /Closed-Loop Output Error Approaches for Drone’s Physics Informed Trajectory Inference/);
  assert.match(intro, /Try first/);
  assert.equal(await page.evaluate(() => document.getElementById('explain').open), false);
  assert.equal(await page.isVisible('#explain-body'), false);
  await page.click('#explain > summary');
  assert.equal(await page.isVisible('#explain-body'), true);
  assert.match(await page.textContent('#explain-body'), /Case 1/);
  // The documentation: a visible link to the book.
  const docs = await page.$$eval('a.doc-link', (as) => as.filter((a) => a.offsetParent !== null).map((a) => a.getAttribute('href')));
  assert.ok(docs.includes('docs/index.html'), JSON.stringify(docs));
  await page.screenshot({ path: path.join(shots, 'reader-desktop.png') });
  assert.deepEqual(problems, []);
  await page.close();
});

// ---------------------------------------------------------------- colour checks

const channel = (c) => (c <= 0.04045 ? c / 12.92 : ((c + 0.055) / 1.055) ** 2.4);
/** `rgb(r, g, b)` or `#rrggbb` as linear RGB in [0, 1]. */
function linear(css) {
  const m = /^#([0-9a-f]{6})$/i.exec(css);
  const v = m ? [0, 2, 4].map((i) => parseInt(m[1].slice(i, i + 2), 16)) : css.match(/[\d.]+/g).slice(0, 3).map(Number);
  return v.map((x) => channel(x / 255));
}
const luminance = ([r, g, b]) => 0.2126 * r + 0.7152 * g + 0.0722 * b;
/** WCAG contrast ratio of two CSS colours. */
export function contrast(a, b) {
  const [x, y] = [luminance(linear(a)), luminance(linear(b))];
  return (Math.max(x, y) + 0.05) / (Math.min(x, y) + 0.05);
}
/** Machado, Oliveira and Fernandes (2009), severity 1, on linear RGB. */
const CVD = {
  protanopia: [[0.152286, 1.052583, -0.204868], [0.114503, 0.786281, 0.099216], [-0.003882, -0.048116, 1.051998]],
  deuteranopia: [[0.367322, 0.860646, -0.227968], [0.280085, 0.672501, 0.047413], [-0.011820, 0.042940, 0.968881]],
  tritanopia: [[1.255528, -0.076749, -0.178779], [-0.078411, 0.930809, 0.147602], [0.004733, 0.691367, 0.303900]],
};
function lab([r, g, b]) {
  const f = (t) => (t > 0.008856 ? Math.cbrt(t) : 7.787 * t + 16 / 116);
  const X = (0.4124 * r + 0.3576 * g + 0.1805 * b) / 0.95047;
  const Y = 0.2126 * r + 0.7152 * g + 0.0722 * b;
  const Z = (0.0193 * r + 0.1192 * g + 0.9505 * b) / 1.08883;
  return [116 * f(Y) - 16, 500 * (f(X) - f(Y)), 200 * (f(Y) - f(Z))];
}
/** The smallest CIELAB distance between two of `colours`, as seen with `matrix` (none: normal vision). */
function closest(colours, matrix) {
  const seen = colours.map((c) => {
    const l = linear(c);
    return lab(matrix ? matrix.map((row) => Math.min(1, Math.max(0, row[0] * l[0] + row[1] * l[1] + row[2] * l[2]))) : l);
  });
  let min = Infinity;
  for (let i = 0; i < seen.length; i++) for (let j = i + 1; j < seen.length; j++) min = Math.min(min, Math.hypot(...seen[i].map((v, k) => v - seen[j][k])));
  return min;
}

test('Table II fits 1400 px with no sideways scrolling; a legend of the thresholds, marks besides colours, a colour-blind-safe palette, units, why the paper differs', async () => {
  // compare: five cases, the widest Table II.
  const { page, problems } = await open(`?preset=compare#s=${encodeURIComponent(JSON.stringify({ horizon: 10 }))}`);
  await page.waitForFunction(() => document.body.dataset.bound !== 'computing', null, { timeout: 60000 });
  const boxes = await page.$$eval('#table2, #table2 .table-wrap, #tables', (es) => es.map((e) => ({ id: e.id || e.getAttribute('aria-label'), scroll: e.scrollWidth, client: e.clientWidth })));
  assert.ok(boxes.length >= 7, JSON.stringify(boxes));
  for (const b of boxes) assert.ok(b.scroll <= b.client, `${b.id}: ${b.scroll} px wide in a ${b.client} px box`);
  // The legend states the thresholds; each status has its own mark as well as its colour.
  const legend = await page.textContent('#tables-legend');
  assert.match(legend, /under 1 %/);
  assert.match(legend, /under 10 %/);
  const marks = await page.$$eval('#tables-legend span', (ss) => ss.map((s) => ({ cls: s.className, mark: getComputedStyle(s, '::before').content, color: getComputedStyle(s).color })));
  assert.deepEqual(marks.map((m) => m.cls), ['good', 'fair', 'poor']);
  assert.equal(new Set(marks.map((m) => m.mark)).size, 3, JSON.stringify(marks));
  for (const m of marks) assert.ok(m.mark !== 'none' && m.mark.length > 2, JSON.stringify(m));
  const unmarked = await page.$$eval('#tables td.good, #tables td.fair, #tables td.poor', (ts) => ts.filter((t) => ['none', 'normal', ''].includes(getComputedStyle(t, '::before').content)).length);
  assert.equal(unmarked, 0, 'a status cell without its mark');
  // The palette: apart under each colour-vision deficiency, readable on the panel.
  const colours = marks.map((m) => m.color);
  const bg = await page.evaluate(() => getComputedStyle(document.getElementById('panel-tables')).backgroundColor);
  for (const [name, matrix] of [['normal vision', null], ...Object.entries(CVD)]) {
    const d = closest(colours, matrix);
    assert.ok(d >= 20, `${name}: two status colours ${d.toFixed(1)} apart in CIELAB (${colours.join(', ')})`);
  }
  for (const c of colours) assert.ok(contrast(c, bg) >= 4.5, `${c} on ${bg}: ${contrast(c, bg).toFixed(2)}:1`);
  // Every table states its units: Table II per row, the others in their caption.
  const units = await page.$$eval('#table2 tbody th', (ths) => ths.map((th) => th.querySelector('.unit')?.textContent.trim() ?? ''));
  assert.equal(units.length, 9 * 5);
  assert.ok(units.every((u) => u.length > 0), JSON.stringify(units));
  const captions = await page.$$eval('#tables table', (ts) => ts.filter((t) => !t.closest('#table2')).map((t) => t.caption.textContent));
  assert.ok(captions.length >= 3, JSON.stringify(captions));
  for (const c of captions) assert.match(c, / in m |\(m\)|dimensionless|in s\b/, `a table without units: ${c}`);
  // Why the live figures differ from the paper's, linked to the interpretation choices.
  assert.match(await page.textContent('#tables-why'), /differ from the paper/);
  assert.equal(await page.getAttribute('#tables-why a', 'href'), 'docs/interpretation.html');
  await page.locator('#panel-tables').screenshot({ path: path.join(shots, 'reader-tables.png') });
  assert.deepEqual(problems, []);
  await page.close();
});

/** The legend values of case label `label` in every chart on display (uPlot's legend rows). */
const legendValues = (page, label) => page.$$eval('#views .plot', (plots, l) => plots.filter((p) => p.offsetParent !== null).flatMap((p) => [...p.querySelectorAll('.u-legend tr.u-series')]
  .filter((r) => r.querySelector('th')?.textContent.trim() === l).map((r) => r.querySelector('td')?.textContent ?? '')), label);

/** The blob the page hands to a download when `button` is clicked, as text. */
const downloaded = (page, button) => page.evaluate((id) => new Promise((resolve) => {
  const orig = URL.createObjectURL;
  URL.createObjectURL = (blob) => { blob.text().then(resolve); URL.createObjectURL = orig; return orig(blob); };
  document.getElementById(id).click();
}), button);

test('a diverged case (the intent flight without holding the estimates on its alarm): Case 1’s divergence is said in its legends, Table II and III, the JSON and CSV downloads and the sweep, not shown as final values', async () => {
  // The `intent` preset holds each case's estimates at its alarm; without the hold Case 1's
  // paper law diverges after the switch.
  const s = { alarm: { enabled: true, hold: false }, reference: { switch: { at: 60, position: { hover: [-2, 0, 2] } } } };
  const { page, problems } = await open(`#s=${encodeURIComponent(JSON.stringify(s))}`);
  const msg = await page.textContent('#messages');
  const m = /Case 1 physics diverged at t = (\d+\.\d{3}) s/.exec(msg);
  assert.ok(m, msg);
  const T = Number(m[1]);
  // Every chart's legend of Case 1 says it diverged, at its time; Case 2's shows its value.
  const c1 = await legendValues(page, 'C1');
  assert.ok(c1.length >= 6 + 9 + 3, `C1 legends: ${c1.length}`);
  for (const v of c1) assert.equal(v, `diverged at t = ${T.toFixed(2)} s`);
  const c2 = await legendValues(page, 'C2');
  assert.ok(c2.length > 0 && c2.every((v) => /^-?\d/.test(v)), JSON.stringify(c2));
  // Table II (the block's caption and its θ̂ header), Table III and the truth table.
  const captions = await page.$$eval('#table2 caption', (cs) => cs.map((c) => c.textContent));
  assert.match(captions[0], new RegExp(`^Case 1 physics — diverged at t = ${m[1]} s`));
  assert.doesNotMatch(captions[1], /diverged/);
  const heads = await page.$$eval('#tables thead th', (ths) => ths.map((t) => t.textContent));
  assert.ok(heads.includes(`Case 1 θ̂ at t = ${m[1]} s (diverged)`), JSON.stringify(heads));
  assert.ok(heads.includes(`Case 1 (diverged at t = ${m[1]} s)`), 'Table III');
  assert.ok(heads.includes(`Case 1 (ratio; diverged at t = ${m[1]} s)`), 'the truth table');
  // The downloads: the JSON's status per case, a message beside the CSV.
  const json = JSON.parse(await downloaded(page, 'btn-json'));
  assert.match(json.status.case1, new RegExp(`^diverged at t = ${m[1]} s`));
  assert.match(json.status.case2, /^ran to t = 100\.000 s/);
  assert.equal(json.report.cases[0].divergence.time, T);
  await downloaded(page, 'btn-csv');
  await page.waitForFunction(() => /CSV, Case 1's columns end at t = /.test(document.getElementById('messages').textContent));
  // The sweep: the diverged seed with its time.
  await page.fill('#sweep-n', '2');
  await page.click('#btn-sweep');
  await page.waitForFunction(() => document.body.dataset.sweep === 'done', null, { timeout: 120000 });
  const sweep = await page.$$eval('#sweep-table caption', (cs) => cs.map((c) => c.textContent));
  assert.match(sweep[0], new RegExp(`seed 1 diverged at t = ${m[1]} s`));
  // Drawn as it runs: back at t = 0 and one step on, nothing has diverged yet, whatever the
  // end of the last run was.
  await page.click('#btn-reset');
  await page.click('#btn-step');
  const early = await legendValues(page, 'C1');
  assert.ok(early.length > 0 && early.every((v) => /^-?\d/.test(v)), JSON.stringify(early.slice(0, 3)));
  assert.doesNotMatch(await page.textContent('#tables'), /diverged/);
  assert.deepEqual(problems, []);
  await page.close();
});

test('the drone family names each run where a case diverged with its time', async () => {
  const s = { horizon: 5, cases: { physics: { gamma: Array(9).fill(1e7) } } };
  const { page, problems } = await open(`#s=${encodeURIComponent(JSON.stringify(s))}`);
  await page.fill('#family-drones', '2');
  await page.click('#btn-family');
  await page.waitForFunction(() => document.body.dataset.family === 'done', null, { timeout: 120000 });
  const caption = await page.$$eval('#family-table table caption', (cs) => cs.map((c) => c.textContent).find((t) => /^Case 1 /.test(t)));
  assert.match(caption, /diverged 2 \(drone 0, seed 1 diverged at t = \d+\.\d{3} s; drone 1, seed 1 diverged at t = \d+\.\d{3} s\), left out/);
  assert.deepEqual(problems, []);
  await page.close();
});

test('phone (390×844): jump links reach the plots, tables and controls in one tap; a slim play bar; presets that wrap; every touch target ≥ 44 px; the documentation', async () => {
  const { page, problems } = await open('', { viewport: { width: 390, height: 844 } });
  const hash = await page.evaluate(() => location.hash);
  const jumpBottom = await page.evaluate(() => document.getElementById('jump').getBoundingClientRect().bottom);
  for (const [name, target] of [['Controls', '#controls'], ['Tables', '#panel-tables'], ['Plots', '#panel-path']]) {
    const link = page.locator('#jump a', { hasText: name });
    assert.equal(await link.isVisible(), true, name);
    await link.click();
    await page.waitForTimeout(300);
    const r = await page.evaluate((s) => document.querySelector(s).getBoundingClientRect().toJSON(), target);
    assert.ok(r.top >= jumpBottom - 2 && r.top < 844 - 100, `${name}: ${target} at ${r.top} px after one tap (bar to ${jumpBottom})`);
    assert.equal(await page.evaluate(() => location.hash), hash, 'the scenario stays in the URL');
  }
  assert.equal(await page.isVisible('#jump a.doc-link'), true, 'the documentation link on a phone');
  // The fixed play bar: one row, at most a tenth of the screen.
  const bar = await page.evaluate(() => document.getElementById('transport').getBoundingClientRect().toJSON());
  assert.ok(bar.height <= 84.4, `play bar ${bar.height} px of 844`);
  assert.ok(bar.bottom <= 844 + 1 && bar.top >= 844 - bar.height - 1, JSON.stringify(bar));
  // The presets wrap, or their strip shows that it scrolls: its label says so (with the
  // number of presets) and a shadow marks the side with more.
  const strip = await page.evaluate(() => {
    const e = document.getElementById('preset-buttons');
    return { scroll: e.scrollWidth, client: e.clientWidth, cue: getComputedStyle(document.getElementById('presets-label'), '::after').content, shadow: getComputedStyle(e).backgroundImage, n: e.children.length };
  });
  if (strip.scroll > strip.client) {
    assert.match(strip.cue, new RegExp(`${strip.n}.*scroll sideways`), JSON.stringify(strip));
    assert.match(strip.shadow, /gradient/, 'the shadow at the side with more');
  }
  // Every touch target (controls opened) at least 44 × 44 px; a checkbox by its label; links
  // inside running text are exempt (WCAG 2.5.5).
  await page.evaluate(() => { for (const d of document.querySelectorAll('#controls details, #intro details')) d.open = true; });
  await page.waitForTimeout(200);
  const small = await page.evaluate(() => {
    const out = [];
    const sel = 'button, select, input, textarea, summary, a[href], .u-legend .u-series';
    for (const e of document.querySelectorAll(sel)) {
      if (e.offsetParent === null || e.closest('dialog:not([open]), [hidden]')) continue;
      if (e.matches('a') && e.closest('p, li, td, small, footer')) continue;
      const box = (e.matches('input[type="checkbox"], input[type="radio"]') && e.labels?.[0]) ? e.labels[0] : e;
      const r = box.getBoundingClientRect();
      if (r.height < 43.5 || r.width < 43.5) out.push(`${e.tagName.toLowerCase()}#${e.id || ''}.${e.className || ''} “${(e.textContent || e.getAttribute('aria-label') || '').trim().slice(0, 30)}” ${r.width.toFixed(0)}×${r.height.toFixed(0)}`);
    }
    return out;
  });
  assert.deepEqual(small, []);
  await page.evaluate(() => { for (const d of document.querySelectorAll('#controls details, #intro details')) d.open = false; window.scrollTo(0, 0); });
  await page.screenshot({ path: path.join(shots, 'reader-phone.png') });
  assert.deepEqual(problems, []);
  await page.close();
});

/** `cloe defaults --preset NAME` of the native CLI (built by scripts/test.sh). */
const cliDefaults = (name) => JSON.parse(execFileSync(path.join(root, 'target/release/cloe'), ['defaults', '--preset', name], { encoding: 'utf8' }));

test('Reset to defaults, beside back to t = 0, restores what cloe defaults --preset prints', async () => {
  const changed = { seed: 5, horizon: 8 };
  const { page, problems } = await open(`?preset=robust#s=${encodeURIComponent(JSON.stringify(changed))}`);
  const shown = async () => JSON.parse(await page.inputValue('#controls textarea[data-path=""]'));
  assert.equal((await shown()).seed, 5);
  // Beside the button back to t = 0.
  const [reset, defaults] = await page.$$eval('#btn-reset, #btn-defaults', (bs) => bs.map((b) => b.getBoundingClientRect().toJSON()));
  assert.ok(Math.abs(defaults.top - reset.top) < 2 && defaults.left - reset.right < 20, 'side by side');
  await page.hover('#btn-defaults');
  assert.match(await page.getAttribute('#btn-defaults', 'title'), /cloe defaults --preset robust/);
  await page.click('#btn-defaults');
  await waitDone(page);
  assert.deepEqual(await shown(), cliDefaults('robust'));
  assert.equal(await page.inputValue('[data-path="seed"]'), String(cliDefaults('robust').seed));
  assert.match(await page.getAttribute('button[data-preset="robust"]', 'aria-pressed'), /true/);
  assert.deepEqual(problems, []);
  await page.close();
});

/** The image the page downloads when `selector` is clicked: its type, size and inked pixels. */
const downloadedImage = (page, selector) => page.evaluate((sel) => new Promise((resolve) => {
  const orig = URL.createObjectURL;
  URL.createObjectURL = (blob) => {
    URL.createObjectURL = orig;
    (async () => {
      const head = new Uint8Array(await blob.slice(0, 8).arrayBuffer());
      const bmp = await createImageBitmap(blob);
      const c = new OffscreenCanvas(bmp.width, bmp.height);
      const ctx = c.getContext('2d');
      ctx.drawImage(bmp, 0, 0);
      const d = ctx.getImageData(0, 0, bmp.width, bmp.height).data;
      const first = [d[0], d[1], d[2]];
      let ink = 0;
      for (let i = 0; i < d.length; i += 4) if (Math.abs(d[i] - first[0]) + Math.abs(d[i + 1] - first[1]) + Math.abs(d[i + 2] - first[2]) > 60) ink++;
      resolve({ type: blob.type, bytes: blob.size, png: [...head].join(','), width: bmp.width, height: bmp.height, ink });
    })();
    return orig(blob);
  };
  document.querySelector(sel).click();
}), selector);

test('each plot downloads as a PNG image at twice its size on screen, not blank', async () => {
  const { page, problems } = await open('');
  const buttons = await page.$$eval('#views .plot', (ps) => ps.filter((p) => p.offsetParent !== null).map((p) => !!p.querySelector(':scope > button.plot-png')));
  assert.ok(buttons.length >= 18 && buttons.every(Boolean), 'a PNG button on every chart');
  for (const sel of ['#theta-grid .plot:first-child .plot-png', '#states-grid .plot:nth-child(3) .plot-png', '#btn-path-png']) {
    const chart = sel === '#btn-path-png' ? '#path3d' : sel.replace(/ \.plot-png$/, ' canvas');
    const cssWidth = await page.evaluate((s) => document.querySelector(s).getBoundingClientRect().width, chart);
    const img = await downloadedImage(page, sel);
    assert.equal(img.type, 'image/png', sel);
    assert.equal(img.png, '137,80,78,71,13,10,26,10', 'the PNG signature');
    assert.ok(Math.abs(img.width - 2 * cssWidth) <= 6, `${sel}: ${img.width} px for ${cssWidth} CSS px`);
    assert.ok(img.ink > 5000, `${sel}: ${img.ink} inked pixels`);
  }
  // The page's own charts keep their pixel ratio.
  assert.equal(await page.evaluate(() => window.devicePixelRatio), 1);
  assert.deepEqual(problems, []);
  await page.close();
});

test('a dark theme follows prefers-color-scheme; every case colour stands 3:1 against the panel in both themes', async () => {
  const s = `?preset=compare#s=${encodeURIComponent(JSON.stringify({ horizon: 5 }))}`;
  for (const scheme of ['light', 'dark']) {
    const { page, problems } = await open(s, { colorScheme: scheme });
    const look = await page.evaluate(() => {
      const c = document.getElementById('path3d');
      const px = c.getContext('2d').getImageData(3, 3, 1, 1).data;
      const markers = [...document.querySelectorAll('#theta-grid .plot:first-child .u-legend tr.u-series')].map((r) => ({ label: r.querySelector('th').textContent.trim(), color: getComputedStyle(r.querySelector('.u-marker')).borderColor }));
      const bg = (e) => getComputedStyle(e).backgroundColor;
      return { body: bg(document.body) === 'rgba(0, 0, 0, 0)' ? bg(document.documentElement) : bg(document.body), text: getComputedStyle(document.body).color, panel: getComputedStyle(document.getElementById('panel-path')).backgroundColor, canvas: `rgb(${px[0]}, ${px[1]}, ${px[2]})`, markers };
    });
    const dark = scheme === 'dark';
    const lum = (c) => luminance(linear(c));
    assert.equal(lum(look.body) < 0.05, dark, `${scheme} page background ${look.body}`);
    assert.ok(contrast(look.text, look.body) >= 7, `${scheme} text ${look.text} on ${look.body}`);
    assert.ok(contrast(look.canvas, look.panel) < 1.1, `${scheme}: the 3-D view's background ${look.canvas} is the panel's ${look.panel}`);
    // Every case's colour (the legend's marker) and the truth's against the panel.
    const cases = look.markers.filter((m) => /^[CK]\d$/.test(m.label));
    assert.equal(cases.length, 5, JSON.stringify(look.markers));
    for (const m of [...cases, look.markers.find((x) => x.label === 'true')]) assert.ok(contrast(m.color, look.panel) >= 3, `${scheme}: ${m.label} ${m.color} on ${look.panel}: ${contrast(m.color, look.panel).toFixed(2)}:1`);
    // The tables' status colours, readable and apart in this theme too.
    const status = await page.$$eval('#tables-legend span', (ss) => ss.map((x) => getComputedStyle(x).color));
    for (const c of status) assert.ok(contrast(c, look.panel) >= 4.5, `${scheme}: ${c} on ${look.panel}`);
    for (const [name, matrix] of [['normal vision', null], ...Object.entries(CVD)]) assert.ok(closest(status, matrix) >= 20, `${scheme}, ${name}: ${status}`);
    if (dark) await page.screenshot({ path: path.join(shots, 'reader-dark.png') });
    assert.deepEqual(problems, []);
    await page.close();
  }
});

test('each preset shows its expected run time before it runs', async () => {
  const { page, problems } = await open('');
  const times = await page.$$eval('#preset-buttons button', (bs) => Object.fromEntries(bs.map((b) => [b.dataset.preset, b.textContent])));
  for (const [id, text] of Object.entries(times)) assert.match(text, /· about \d+ s$/, id);
  const s = (id) => Number(/about (\d+) s/.exec(times[id])[1]);
  assert.ok(s('compare-nine') > s('robust') && s('robust') > s('paper') && s('paper') >= s('case3'), JSON.stringify(times));
  // Against the run on display (the paper's): printed, not asserted (a time depends on the
  // machine's load; the ratios are in the book's performance chapter).
  const wall = Number(await page.getAttribute('#timing', 'data-wall-ms')) / 1000;
  console.log(`# paper preset: expected ${s('paper')} s, ran in ${wall.toFixed(1)} s`);
  assert.ok(wall > 0, 'the run was timed');
  assert.deepEqual(problems, []);
  await page.close();
});

test('small things: the timing line when nothing re-ran, the buttons after it stay put, the Lyapunov title, a physical drone in round figures, Space after a click', async () => {
  const { page, problems } = await open(`#s=${encodeURIComponent(JSON.stringify({ horizon: 10 }))}`);
  const json = () => page.evaluate(() => document.getElementById('btn-json').getBoundingClientRect().toJSON());
  const before = await json();
  const playTop = await page.evaluate(() => document.getElementById('btn-play').getBoundingClientRect().top);
  assert.ok(Math.abs(before.top - playTop) < 2, 'the play bar in one row');
  // Turning a case off re-runs nothing: the line says so, not "0 of 1 cases (none)".
  await page.evaluate(() => document.querySelector('[data-path="cases.nested.enabled"]').closest('details').open = true);
  await page.click('[data-path="cases.nested.enabled"]');
  await waitDone(page);
  const timing = await page.textContent('#timing');
  assert.doesNotMatch(timing, /none|0 of/);
  assert.match(timing, /nothing re-ran, 2 cases kept/);
  const after = await json();
  assert.deepEqual([after.top, after.left], [before.top, before.left], 'JSON stays where it was');
  // The Lyapunov title names only the functions of the cases that run.
  const title = () => page.$$eval('#errors-grid .u-title', (ts) => ts.map((t) => t.textContent).find((t) => /^Lyapunov/.test(t)));
  assert.equal(await title(), 'Lyapunov functions: V (eq. 9) of C1; W (eq. 23) of C2');
  // Describe the paper's drone physically: round figures (0.56 kg, not 0.5600044800358402).
  await page.click('text=Describe it physically');
  await waitDone(page);
  assert.equal(await page.inputValue('[data-path="plant.physical.mass"]'), '0.56');
  const values = await page.$$eval('[data-path^="plant.physical."]', (es) => es.map((e) => e.value));
  assert.ok(values.length === 6 && values.every((v) => v.length <= 7), JSON.stringify(values));
  // Space plays and pauses after a button was clicked with the mouse.
  await page.click('#btn-step');
  await page.keyboard.press('Space');
  await page.waitForFunction(() => document.getElementById('btn-play').getAttribute('aria-pressed') === 'true');
  await page.keyboard.press('Space');
  await page.waitForFunction(() => document.getElementById('btn-play').getAttribute('aria-pressed') === 'false');
  // A button reached by keyboard keeps Space: it presses that button (Step: 0.1 s on).
  const clock = () => page.evaluate(() => Number(/t = ([\d.]+) s/.exec(document.getElementById('clock').textContent)[1]));
  const t0 = await clock();
  await page.keyboard.press('Shift+Tab');
  await page.keyboard.press('Tab');
  assert.equal(await page.evaluate(() => document.activeElement.id), 'btn-step');
  await page.keyboard.press('Space');
  await page.waitForFunction((t) => Number(/t = ([\d.]+) s/.exec(document.getElementById('clock').textContent)[1]) > t, t0);
  assert.equal(await page.getAttribute('#btn-play', 'aria-pressed'), 'false');
  assert.deepEqual(problems, []);
  await page.close();
});
