// End-to-end test of the playground in Debian's headless Chromium, driven by playwright-core.
// Serves the built site (www/) under a sub-path, as static hosting of a repository's pages
// does, and checks: no console errors and no request outside the origin; every plot canvas
// has drawn; presets change the plots; a shared URL reproduces its scenario; bad or hostile
// URL values show a readable message and fall back to the defaults; embed mode; divergence
// message; screenshots (target/e2e/*.png).
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import os from 'node:os';
import { execFileSync } from 'node:child_process';
import { root, startServer, launchBrowser } from './harness.mjs';

const shots = path.join(root, 'target', 'e2e');
fs.mkdirSync(shots, { recursive: true });
const BASE = '/cloe-drone/';

let server;
let origin;
let browser;

before(async () => {
  let port;
  ({ server, port } = await startServer(['--base', BASE]));
  origin = `http://127.0.0.1:${port}`;
  browser = await launchBrowser();
});

after(async () => {
  await browser?.close();
  server?.kill();
});

/**
 * Runs in every page and frame the test opens, before any of its scripts: collects the
 * page's Content-Security-Policy violations from its first moment and, in the playground,
 * loads the test hook (www/test-hook.js, which the page itself never loads) that defines
 * the rest of `globalThis.cloeTest`.
 */
function testHook(base) {
  const hook = (globalThis.cloeTest = { cspViolations: [] });
  document.addEventListener('securitypolicyviolation', (e) => hook.cspViolations.push(`${e.violatedDirective}: ${e.blockedURI}`));
  if (location.pathname.startsWith(base)) import(new URL('test-hook.js', location.href).href);
}

/** A fresh page with the test hook. */
async function newPage(viewport) {
  const page = await browser.newPage({ viewport });
  await page.addInitScript(testHook, BASE);
  return page;
}

/** Opens `url` in a fresh page; collects console errors and foreign requests. */
async function open(url, viewport = { width: 1400, height: 900 }) {
  const page = await newPage(viewport);
  const problems = [];
  page.on('console', (m) => { if (m.type() === 'error' || m.type() === 'warning') problems.push(`console ${m.type()}: ${m.text()}`); });
  page.on('pageerror', (e) => problems.push(`page error: ${e.message}`));
  page.on('request', (r) => { if (!r.url().startsWith(origin) && !r.url().startsWith('data:') && !r.url().startsWith('blob:')) problems.push(`foreign request: ${r.url()}`); });
  await page.goto(url);
  await waitDone(page);
  return { page, problems };
}

async function waitDone(page) {
  // Let a run started by the last action begin before waiting for its end.
  await page.waitForTimeout(50);
  await page.waitForFunction(() => document.body.dataset.state === 'done' && !document.querySelector('#progress.busy'), null, { timeout: 30000 });
}

/** For every canvas: number of pixels that are not background white/transparent. */
async function inkPerCanvas(page) {
  return page.evaluate(() => [...document.querySelectorAll('canvas')]
    .filter((c) => c.offsetParent !== null)
    .map((c) => {
      const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
      let ink = 0;
      for (let i = 0; i < d.length; i += 4) if (d[i + 3] > 0 && (d[i] < 235 || d[i + 1] < 235 || d[i + 2] < 235)) ink++;
      return { id: c.id || c.parentElement.className, ink };
    }));
}

async function canvasHash(page, selector) {
  return page.evaluate((sel) => {
    const c = document.querySelector(sel);
    const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
    let h = 0;
    for (let i = 0; i < d.length; i += 16) h = (h * 31 + d[i]) >>> 0;
    return h;
  }, selector);
}

/** The tables' text once Table II's Cramér–Rao column has settled (its bound is computed in a worker). */
const tableText = async (page) => {
  await page.waitForFunction(() => document.body.dataset.bound !== 'computing', null, { timeout: 60000 });
  return page.textContent('#tables');
};

/** The CSV the page's download button produces. */
const csvOf = (p) => p.evaluate(() => new Promise((resolve) => {
  const orig = URL.createObjectURL;
  URL.createObjectURL = (blob) => { blob.text().then(resolve); URL.createObjectURL = orig; return orig(blob); };
  document.getElementById('btn-csv').click();
}));

/** A hash of every number on display (the page's test hook). */
const digest = (p) => p.evaluate(() => globalThis.cloeTest.digest());

/** Sets the control of field `field` (opening its section) and waits for the re-run. */
async function setControl(page, field, value) {
  const sel = `[data-path="${field}"]`;
  await page.evaluate((s) => document.querySelector(s).closest('details')?.setAttribute('open', ''), sel);
  await page.fill(sel, String(value));
  await page.press(sel, 'Enter');
  await waitDone(page);
}

/** Waits for Table II's Cramér–Rao bound of the run on display (computed in a worker). */
async function waitBound(page) {
  await page.waitForFunction(() => ['done', 'failed'].includes(document.body.dataset.bound), null, { timeout: 60000 });
}

const median = (xs) => [...xs].sort((a, b) => a - b)[Math.floor(xs.length / 2)];

test('page loads, draws every plot, no errors, only same-origin requests', async () => {
  const { page, problems } = await open(`${origin}${BASE}`);
  assert.deepEqual(problems, []);
  const inks = await inkPerCanvas(page);
  // 1 path + 6 states + 9 θ̂ + 2 errors.
  assert.ok(inks.length >= 18, `canvases: ${inks.length}`);
  for (const c of inks) assert.ok(c.ink > 500, `blank canvas ${c.id}: ${c.ink}`);
  const text = await tableText(page);
  assert.match(text, /Table II/);
  assert.match(text, /\[1\.7884\]/, 'paper value beside ours');
  const timing = await page.getAttribute('#timing', 'data-wall-ms');
  console.log(`# first run of 3 cases × 100 s at page load in headless Chromium: ${Number(timing).toFixed(0)} ms wall`);
  // A control change re-runs the scenario: report its wall time (a benchmark figure, not an
  // assertion; see scripts/bench.sh for the protocol).
  for (const seed of [2, 3]) {
    await page.fill('input[data-path="seed"]', String(seed));
    await page.press('input[data-path="seed"]', 'Enter');
    await waitDone(page);
    const wall = Number(await page.getAttribute('#timing', 'data-wall-ms'));
    const compute = Number(await page.getAttribute('#timing', 'data-compute-ms'));
    console.log(`# re-run after a control change: ${wall.toFixed(0)} ms wall (${compute.toFixed(0)} ms stepping)`);
  }
  await waitBound(page);
  await page.screenshot({ path: path.join(shots, 'desktop.png'), fullPage: true });
  await page.close();
});

test('switching presets changes the plots and the URL', async () => {
  const { page, problems } = await open(`${origin}${BASE}`);
  const before = await canvasHash(page, '#theta-grid canvas');
  const hashBefore = await page.evaluate(() => location.hash);
  await page.click('button[data-preset="case2"]');
  await waitDone(page);
  assert.equal(await page.getAttribute('button[data-preset="case2"]', 'aria-pressed'), 'true');
  const after = await canvasHash(page, '#theta-grid canvas');
  assert.notEqual(after, before);
  assert.notEqual(await page.evaluate(() => location.hash), hashBefore);
  const text = await tableText(page);
  assert.match(text, /Case 2 θ̂/);
  assert.doesNotMatch(text, /Case 1 θ̂/);
  assert.deepEqual(problems, []);
  await page.close();
});

test('a shared URL reproduces its scenario exactly', async () => {
  const { page } = await open(`${origin}${BASE}`);
  // Change the seed and the horizon through the controls.
  await page.fill('input[data-path="seed"]', '7');
  await page.press('input[data-path="seed"]', 'Enter');
  await waitDone(page);
  await page.fill('input[data-path="horizon"]', '30');
  await page.press('input[data-path="horizon"]', 'Enter');
  await waitDone(page);
  const url = await page.evaluate(() => location.href);
  assert.match(url, /#s=/);
  const tables = await tableText(page);
  assert.match(tables, /t = 30\.00 s/);
  const { page: other, problems } = await open(url);
  assert.equal(await tableText(other), tables);
  assert.equal(await other.inputValue('input[data-path="seed"]'), '7');
  assert.deepEqual(problems, []);
  await page.close();
  await other.close();
});

test('bad or hostile URL values show a message and fall back to the defaults', async () => {
  const defaults = await (async () => {
    const { page } = await open(`${origin}${BASE}`);
    const t = await tableText(page);
    await page.close();
    return t;
  })();
  const cases = [
    ['#s=' + encodeURIComponent('{"dt":"fast"}'), /`dt`/],
    ['#s=' + encodeURIComponent('{"horizon":1e308}'), /`horizon`/],
    ['#s=' + encodeURIComponent('{"<img src=x onerror=alert(1)>":1}'), /unknown field/],
    ['#s=' + encodeURIComponent('<script>alert(1)</script>'), /not valid JSON/],
    ['#s=' + encodeURIComponent('[1,2,3]'), /not a JSON object/],
    ['#s=' + encodeURIComponent('{"cases":{"admittance":{"lambda2":[20,2,2,2,2,2]}}}'), /lambda2\[0\]/],
    ['?plots=<b>x</b>', /unknown plots/],
  ];
  for (const [suffix, pattern] of cases) {
    const { page, problems } = await open(`${origin}${BASE}${suffix}`);
    const msg = await page.textContent('#messages');
    assert.match(msg, pattern, suffix);
    if (suffix.startsWith('#')) {
      assert.match(msg, /defaults/, suffix);
      assert.equal(await tableText(page), defaults, `${suffix} did not fall back to the defaults`);
    }
    // Nothing from the URL became markup.
    assert.equal(await page.locator('#messages img, #messages script, #messages b').count(), 0);
    assert.deepEqual(problems, [], suffix);
    if (suffix.includes('img')) await page.screenshot({ path: path.join(shots, 'bad-url.png') });
    await page.close();
  }
});

test('embed mode shows only the chosen plots with minimal chrome', async () => {
  const { page, problems } = await open(`${origin}${BASE}?embed=1&plots=path,theta`);
  assert.equal(await page.isVisible('#chrome-header'), false);
  assert.equal(await page.isVisible('#controls'), false);
  assert.equal(await page.isVisible('#panel-path'), true);
  assert.equal(await page.isVisible('#panel-theta'), true);
  assert.equal(await page.isVisible('#panel-states'), false);
  assert.equal(await page.isVisible('#open-full'), true);
  assert.deepEqual(problems, []);
  await page.screenshot({ path: path.join(shots, 'embed.png'), fullPage: true });
  await page.close();
});

test('a diverging case stops with a visible message', async () => {
  const s = { horizon: 5, cases: { physics: { gamma: Array(9).fill(1e7) } } };
  const { page, problems } = await open(`${origin}${BASE}#s=${encodeURIComponent(JSON.stringify(s))}`);
  const msg = await page.textContent('#messages');
  assert.match(msg, /Case 1 physics diverged at t = /);
  assert.doesNotMatch(msg, /Case 1 \(Case 1/, "the case named once");
  assert.doesNotMatch(await tableText(page), /NaN/);
  // Table II says the diverged case's estimates are those at its divergence, not at the end.
  assert.match(await tableText(page), /Case 1 θ̂ at t = \d+\.\d{3} s \(diverged\)/);
  assert.match(await tableText(page), /a diverged case: at its divergence/);
  assert.deepEqual(problems, []);
  await page.close();
});

test('a case that estimates a disturbance, a motor lag and a latency shows them beside Table II', async () => {
  const motor_lag = { prior: 0.015, sd: 0.015 };
  const latency = { prior: 0.0025, sd: 0.0025 };
  const law = { gauss_newton: { prior_sd: 0.5, sensitivity: 'exact', disturbance: 1, motor_lag, latency } };
  const theta = [1.7857, 0.1786, 70.4225, 70.4225, 35.2113, -1.0, 1.0, 0.0, 9.81];
  const wind = { mean: [3, 0, 0], gust_sd: [0, 0, 0], gust_time: 1 };
  // Case 1 with the three nuisance parameters, the full-state Kalman comparator with two.
  const kalman_full = { enabled: true, disturbance: 1, motor_lag };
  const s = { horizon: 5, plant: { theta, wind, motor_lag: 0.02 }, noise: { delay: 0.002 }, cases: { physics: { law }, kalman_full } };
  const { page, problems } = await open(`${origin}${BASE}#s=${encodeURIComponent(JSON.stringify(s))}`);
  const text = await tableText(page);
  assert.match(text, /Estimated beside Θ̂: a constant disturbance d̂/);
  assert.match(text, /d_x \(m\/s²\)\s*-?\d[\d.e-]* ± \d/);
  assert.match(text, /τ \(ms\)\s*\d[\d.e-]* ± \d/);
  assert.match(text, /δ \(ms\)\s*\d[\d.e-]* ± \d/);
  assert.doesNotMatch(text, /NaN/);
  const nuisance = await page.evaluate(() => {
    const t = [...document.querySelectorAll('#tables table')].find((x) => /Estimated beside/.test(x.caption?.textContent ?? ''));
    return t ? [...t.rows].map((r) => [...r.cells].map((c) => c.textContent)) : null;
  });
  assert.deepEqual(nuisance?.[0], ['', 'Case 1', 'Case 4']);
  for (const r of nuisance.slice(1)) {
    // The comparator does not estimate a latency.
    const cells = r[0] === 'δ (ms)' ? r.slice(1, 2) : r.slice(1);
    assert.ok(cells.every((v) => /\d ± \d/.test(v)), r.join(' | '));
    if (r[0] === 'δ (ms)') assert.equal(r[2], '—');
  }
  assert.deepEqual(problems, []);
  await page.close();
});

test('phone-width layout and keyboard play/pause', async () => {
  const { page, problems } = await open(`${origin}${BASE}`, { width: 390, height: 844 });
  const overflow = await page.evaluate(() => document.documentElement.scrollWidth - window.innerWidth);
  assert.ok(overflow <= 1, `horizontal overflow ${overflow}px`);
  await page.focus('#btn-play');
  await page.keyboard.press('Enter');
  await page.waitForFunction(() => document.getElementById('btn-play').getAttribute('aria-pressed') === 'true');
  await page.keyboard.press('Enter');
  assert.equal(await page.getAttribute('#btn-play', 'aria-pressed'), 'false');
  // Every control has a label.
  const unlabelled = await page.evaluate(() => [...document.querySelectorAll('input, select, textarea')]
    .filter((e) => !(e.labels && e.labels.length) && !e.getAttribute('aria-label')).length);
  assert.equal(unlabelled, 0);
  assert.deepEqual(problems, []);
  await page.screenshot({ path: path.join(shots, 'phone.png'), fullPage: false });
  await page.close();
});

test('a seed sweep runs in a Web Worker while the page stays responsive', async () => {
  const { page, problems } = await open(`${origin}${BASE}#s=${encodeURIComponent(JSON.stringify({ horizon: 10 }))}`);
  await page.fill('#sweep-n', '4');
  await page.click('#btn-sweep');
  // The main thread keeps handling input while the worker runs.
  await page.click('#btn-step');
  assert.match(await page.textContent('#clock'), /t = /);
  await page.waitForFunction(() => document.body.dataset.sweep === 'done', null, { timeout: 60000 });
  const text = await page.textContent('#sweep-table');
  assert.match(text, /Case 1: \|Θ̃ₖ\| % over 4 seeds/);
  assert.match(text, /Case 3/);
  assert.doesNotMatch(text, /NaN/);
  assert.deepEqual(problems, []);
  await page.close();
});

test('the "all nine" preset shows every parameter excited in Case 1', async () => {
  const { page, problems } = await open(`${origin}${BASE}`);
  await page.click('button[data-preset="nine-case1"]');
  await waitDone(page);
  const text = await tableText(page);
  assert.match(text, /Persistent excitation/);
  // 9 parameters excited (✓) in the excitation table of Case 1.
  const ticks = (text.match(/✓/g) || []).length;
  assert.ok(ticks >= 8, `excited parameters shown: ${ticks}`);
  assert.deepEqual(problems, []);
  await page.screenshot({ path: path.join(shots, 'nine.png'), fullPage: true });
  await page.close();
});

test('a re-run on two workers equals the main-thread run exactly', async () => {
  const hash = '#s=' + encodeURIComponent(JSON.stringify({ horizon: 30, seed: 4 }));
  const { page: a, problems: pa } = await open(`${origin}${BASE}${hash}`);
  const { page: b, problems: pb } = await open(`${origin}${BASE}?workers=0${hash}`);
  assert.equal(await a.getAttribute('#timing', 'data-mode'), '2 workers');
  assert.equal(await b.getAttribute('#timing', 'data-mode'), 'main thread');
  assert.equal(await tableText(a), await tableText(b));
  assert.equal(await canvasHash(a, '#theta-grid canvas'), await canvasHash(b, '#theta-grid canvas'));
  // Exports after a worker run finish the run on the main thread: same CSV as the other page.
  const csv = (p) => p.evaluate(() => new Promise((resolve) => {
    const orig = URL.createObjectURL;
    URL.createObjectURL = (blob) => { blob.text().then(resolve); URL.createObjectURL = orig; return orig(blob); };
    document.getElementById('btn-csv').click();
  }));
  assert.equal(await csv(a), await csv(b));
  assert.equal(await digest(a), await digest(b));
  assert.deepEqual(pa, []);
  assert.deepEqual(pb, []);
  await a.close();
  await b.close();
});

test('a case-2 control re-runs only Case 2, bit-identical to a fresh run of the new URL', async () => {
  const hash = '#s=' + encodeURIComponent(JSON.stringify({ horizon: 30, seed: 4 }));
  const { page, problems } = await open(`${origin}${BASE}${hash}`);
  assert.equal(await page.getAttribute('#timing', 'data-rerun'), '1,2,3');
  const before = await digest(page);
  const field = 'cases.admittance.gamma[0]';
  const g = Number(await page.inputValue(`[data-path="${field}"]`));
  await setControl(page, field, g * 3);
  assert.equal(await page.getAttribute('#timing', 'data-rerun'), '2', 'only Case 2 re-ran');
  assert.equal(await page.getAttribute('#timing', 'data-mode'), '2 workers');
  assert.notEqual(await digest(page), before, 'the change changed the results');
  // A Case 1 control: only Case 1 re-runs (it shares a worker with Case 3).
  await setControl(page, 'cases.physics.gamma[8]', 4);
  assert.equal(await page.getAttribute('#timing', 'data-rerun'), '1');
  const url = await page.evaluate(() => location.href);
  const tables = await tableText(page);
  const sum = await digest(page);
  const csv = await csvOf(page);
  for (const fresh of [url, url.replace('#', '?workers=0#')]) {
    const { page: other, problems: po } = await open(fresh);
    assert.equal(await other.getAttribute('#timing', 'data-rerun'), '1,2,3');
    assert.equal(await tableText(other), tables, fresh);
    assert.equal(await digest(other), sum, `plots' data differ: ${fresh}`);
    assert.equal(await csvOf(other), csv);
    assert.deepEqual(po, []);
    await other.close();
  }
  assert.deepEqual(problems, []);
  await page.close();
});

test('a new run cancels the one in progress; the result is the last scenario’s', async () => {
  const { page, problems } = await open(`${origin}${BASE}`);
  const sel = 'input[data-path="seed"]';
  await page.fill(sel, '11');
  await page.press(sel, 'Enter');
  await page.fill(sel, '12');
  await page.press(sel, 'Enter');
  await waitDone(page);
  assert.match(await page.textContent('#clock'), /t = 100\.00 s/);
  const { page: other } = await open(await page.evaluate(() => location.href));
  assert.equal(await other.inputValue(sel), '12');
  assert.equal(await digest(other), await digest(page));
  assert.equal(await tableText(other), await tableText(page));
  assert.deepEqual(problems, []);
  await page.close();
  await other.close();
});

test('timings: one-case control change and full re-run (printed, not asserted)', async () => {
  const { page, problems } = await open(`${origin}${BASE}`);
  const field = 'cases.admittance.gamma[0]';
  const g = Number(await page.inputValue(`[data-path="${field}"]`));
  const times = async (label, change) => {
    const walls = [];
    const computes = [];
    const draws = [];
    for (let i = 0; i < 5; i++) {
      await change(i);
      walls.push(Number(await page.getAttribute('#timing', 'data-wall-ms')));
      computes.push(Number(await page.getAttribute('#timing', 'data-compute-ms')));
      draws.push(Number(await page.getAttribute('#timing', 'data-draw-ms')));
    }
    const rerun = await page.getAttribute('#timing', 'data-rerun');
    console.log(`# ${label} (re-ran ${rerun}): median of 5 ${median(walls).toFixed(0)} ms wall `
      + `(${median(computes).toFixed(0)} ms stepping, ${median(draws).toFixed(0)} ms drawing); all: ${walls.map((w) => w.toFixed(0)).join(', ')} ms`);
  };
  await times('one-case control change (Case 2 Γ1, 3 cases × 100 s)', (i) => setControl(page, field, i % 2 ? g : g * 2));
  for (const [label, f] of [['Case 1 Γ1', 'cases.physics.gamma[0]'], ['Case 3 Γ1', 'cases.nested.gamma[0]']]) {
    const v = Number(await page.inputValue(`[data-path="${f}"]`));
    await times(`one-case control change (${label}, 3 cases × 100 s)`, (i) => setControl(page, f, i % 2 ? v : v * 2));
  }
  await times('full re-run (seed change, 3 cases × 100 s)', (i) => setControl(page, 'seed', 20 + i));
  assert.deepEqual(problems, []);
  await page.close();
});

test('a heavy first run fills the plots as it advances; the memory it holds (printed, not asserted)', async () => {
  const page = await newPage({ width: 1400, height: 900 });
  const problems = [];
  page.on('pageerror', (e) => problems.push(`page error: ${e.message}`));
  await page.goto(`${origin}${BASE}?preset=compare-robust`);
  await page.waitForFunction(() => document.body.dataset.state === 'running', null, { timeout: 30000 });
  // The samples on display while the workers run (their previews), until the run is done.
  const seen = await page.evaluate(() => new Promise((resolve) => {
    const counts = [];
    const poll = () => {
      if (document.body.dataset.state !== 'running') return resolve(counts);
      counts.push(globalThis.cloeTest.samples());
      setTimeout(poll, 100);
    };
    poll();
  }));
  await waitDone(page);
  const final = await page.evaluate(() => globalThis.cloeTest.samples());
  const partial = seen.filter((n) => n > 0 && n < final);
  assert.ok(partial.length > 0, `no partial display while running (samples seen: ${[...new Set(seen)].join(', ')}; final ${final})`);
  assert.ok(partial.every((n, i) => i === 0 || n >= partial[i - 1]), 'the display only grows');
  assert.equal(await page.getAttribute('#timing', 'data-rerun'), '1,2,3,4,5');
  const mb = (b) => (b / 1048576).toFixed(1);
  for (const preset of ['compare-robust', 'robust', 'paper']) {
    if (preset !== 'compare-robust') {
      await page.click(`button[data-preset="${preset}"]`);
      await waitDone(page);
    }
    const m = await page.evaluate(() => ({ ...globalThis.cloeTest.memory(), heap: performance.memory?.totalJSHeapSize ?? 0 }));
    console.log(`# memory of the ${preset} preset: WebAssembly ${mb(m.total)} MB (page ${m.parts.map(mb).join(' + workers ')}), `
      + `the page's JS heap ${mb(m.heap)} MB (${await page.getAttribute('#timing', 'data-mode')})`);
  }
  assert.deepEqual(problems, []);
  await page.close();
});

test('disabling a case re-runs nothing, enabling it re-runs only it; both equal a fresh run', async () => {
  const hash = '#s=' + encodeURIComponent(JSON.stringify({ horizon: 20, seed: 9 }));
  const { page, problems } = await open(`${origin}${BASE}${hash}`);
  const toggle = async () => {
    const sel = '[data-path="cases.physics.enabled"]';
    await page.evaluate((s) => document.querySelector(s).closest('details')?.setAttribute('open', ''), sel);
    await page.click(sel);
    await waitDone(page);
  };
  for (const expected of ['', '1']) {
    await toggle();
    assert.equal(await page.getAttribute('#timing', 'data-rerun'), expected);
    const { page: other, problems: po } = await open(await page.evaluate(() => location.href));
    assert.equal(await digest(other), await digest(page));
    assert.equal(await tableText(other), await tableText(page));
    assert.deepEqual(po, []);
    await other.close();
  }
  assert.match(await tableText(page), /Case 1 θ̂/);
  assert.deepEqual(problems, []);
  await page.close();
});

test('an invalid control value is reported at its field (the error\'s .field) and the last run stays', async () => {
  const hash = '#s=' + encodeURIComponent(JSON.stringify({ horizon: 10 }));
  const { page, problems } = await open(`${origin}${BASE}${hash}`);
  const tables = await tableText(page);
  const field = 'cases.admittance.lambda2[0]';
  const l1 = await page.inputValue('[data-path="cases.admittance.lambda1[0]"]');
  const sel = `[data-path="${field}"]`;
  await page.evaluate((s) => document.querySelector(s).closest('details')?.setAttribute('open', ''), sel);
  await page.fill(sel, l1);
  await page.press(sel, 'Enter');
  await page.waitForFunction(() => document.querySelector('[aria-invalid="true"]'));
  assert.match(await page.textContent('#messages'), /lambda2\[0\]/);
  assert.deepEqual(await page.evaluate(() => [...document.querySelectorAll('[aria-invalid="true"]')].map((e) => e.dataset.path)), [field]);
  assert.equal(await tableText(page), tables, 'the last valid run stays on screen');
  // A valid value clears the mark and the message.
  await page.fill(sel, String(Number(l1) + 1));
  await page.press(sel, 'Enter');
  await waitDone(page);
  assert.equal(await page.locator('[aria-invalid="true"]').count(), 0);
  assert.doesNotMatch(await page.textContent('#messages'), /lambda2/);
  assert.equal(await page.getAttribute('#timing', 'data-rerun'), '2');
  assert.deepEqual(problems, []);
  await page.close();
});

test('on the main thread (?workers=0) a case control also re-runs only that case, with the same bits', async () => {
  const hash = '#s=' + encodeURIComponent(JSON.stringify({ horizon: 20, seed: 5 }));
  const { page: a, problems: pa } = await open(`${origin}${BASE}?workers=0${hash}`);
  const { page: b, problems: pb } = await open(`${origin}${BASE}${hash}`);
  for (const p of [a, b]) await setControl(p, 'cases.nested.lambda[3]', 77);
  assert.equal(await a.getAttribute('#timing', 'data-mode'), 'main thread');
  assert.equal(await a.getAttribute('#timing', 'data-rerun'), '3');
  assert.equal(await b.getAttribute('#timing', 'data-rerun'), '3');
  assert.equal(await digest(a), await digest(b));
  assert.equal(await tableText(a), await tableText(b));
  assert.equal(await csvOf(a), await csvOf(b));
  assert.deepEqual(pa, []);
  assert.deepEqual(pb, []);
  await a.close();
  await b.close();
});

/** Opens every section of the controls. */
const openAll = (page) => page.evaluate(() => { for (const d of document.querySelectorAll('#controls details')) d.open = true; });
const editor = 'textarea[data-path=""]';

test('the JSON editor and the controls show one state; Apply merges only the editor\'s edits', async () => {
  const hash = '#s=' + encodeURIComponent(JSON.stringify({ horizon: 20 }));
  const { page, problems } = await open(`${origin}${BASE}${hash}`);
  await openAll(page);
  await setControl(page, 'seed', 7);
  // A control edit shows in the editor at once.
  assert.equal(JSON.parse(await page.inputValue(editor)).seed, 7);
  // Edit only the horizon in the editor; meanwhile a control changes the metrics window.
  const text = await page.inputValue(editor);
  assert.ok(text.split('\n').length < 120, `editor lines: ${text.split('\n').length}`);
  await page.fill(editor, text.replace(/"horizon": 20\b/, '"horizon": 12'));
  await setControl(page, 'metrics_start', 3);
  await page.click('#btn-apply-json');
  await waitDone(page);
  assert.equal(await page.inputValue('[data-path="seed"]'), '7', 'Apply kept the control edit of the seed');
  assert.equal(await page.inputValue('[data-path="metrics_start"]'), '3', 'Apply kept the later control edit');
  assert.equal(await page.inputValue('[data-path="horizon"]'), '12');
  const s = JSON.parse(await page.inputValue(editor));
  assert.deepEqual([s.seed, s.horizon, s.metrics_start], [7, 12, 3]);
  assert.equal(await page.evaluate((e) => document.querySelector(e).closest('details').open, editor), true, 'the editor stays open');
  const box = await page.locator(editor).boundingBox();
  assert.ok(box.height >= 300, `editor height ${box.height}px`);
  assert.match(await page.textContent('#clock'), /t = 12\.00 s/);
  assert.deepEqual(problems, []);
  await page.close();
});

test('bad input: one message per field with its label and range, cleared when valid; stale marker', async () => {
  const hash = '#s=' + encodeURIComponent(JSON.stringify({ horizon: 10 }));
  const { page, problems } = await open(`${origin}${BASE}${hash}`);
  const tables = await tableText(page);
  assert.equal(await page.isVisible('#stale-note'), false);
  for (const [field, bad] of [['horizon', 'abc'], ['dt', '1e309']]) {
    await page.fill(`[data-path="${field}"]`, bad);
    await page.press(`[data-path="${field}"]`, 'Enter');
  }
  // The typed text stays; each field has its own message next to it, with label and range.
  assert.equal(await page.inputValue('[data-path="horizon"]'), 'abc');
  const msgs = await page.$$eval('.field-error', (es) => es.map((e) => [e.previousElementSibling.querySelector('[data-path]').dataset.path, e.textContent]));
  assert.equal(msgs.length, 2, JSON.stringify(msgs));
  assert.deepEqual(msgs.map((m) => m[0]), ['horizon', 'dt']);
  assert.match(msgs[0][1], /^Horizon \(s\): .*abc.*\(0, 3600\]/);
  assert.match(msgs[1][1], /^Step dt \(s\): .*1e309.*\(0, 0\.01\]/);
  assert.doesNotMatch(await page.textContent('#messages'), /invalid type: null/);
  assert.equal(await page.isVisible('#stale-note'), true, 'stale marker while a control is invalid');
  assert.equal(await tableText(page), tables, 'the last valid run stays');
  // Fixing one field clears only its message; a valid edit elsewhere still applies.
  await setControl(page, 'horizon', 8);
  assert.deepEqual(await page.$$eval('.field-error', (es) => es.length), 1);
  assert.match(await page.textContent('#clock'), /t = 8\.00 s/);
  assert.equal(await page.isVisible('#stale-note'), true);
  await setControl(page, 'dt', 0.001);
  assert.equal(await page.locator('.field-error').count(), 0);
  assert.equal(await page.locator('[aria-invalid="true"]').count(), 0);
  assert.equal(await page.isVisible('#stale-note'), false);
  assert.equal(await page.textContent('#messages'), '');
  assert.deepEqual(problems, []);
  await page.close();
});

test('Stop ends a long run at once; a new run cancels it and the clock describes the new run', async () => {
  const { page, problems } = await open(`${origin}${BASE}`);
  await page.fill('[data-path="horizon"]', '3600');
  await page.press('[data-path="horizon"]', 'Enter');
  await page.waitForFunction(() => /t = [1-9]\d*\.\d\d s \/ 3600 s/.test(document.getElementById('clock').textContent));
  assert.equal(await page.isEnabled('#btn-stop'), true);
  assert.doesNotMatch(await page.textContent('#timing'), /100,000 steps/, 'no timing of the previous run while running');
  await page.click('#btn-stop');
  await page.waitForFunction(() => document.body.dataset.state === 'stopped');
  assert.match(await page.textContent('#clock'), /\/ 3600 s \(stopped\)/);
  assert.equal(await page.isVisible('#stale-note'), true);
  assert.equal(await page.isEnabled('#btn-stop'), false);
  // Long run again, then back to 100 s while it runs: the 100 s result, timed as one run.
  await page.fill('[data-path="horizon"]', '3000');
  await page.press('[data-path="horizon"]', 'Enter');
  await page.waitForFunction(() => /\/ 3000 s$/.test(document.getElementById('clock').textContent));
  await setControl(page, 'horizon', 100);
  assert.match(await page.textContent('#clock'), /^t = 100\.00 s \/ 100 s$/);
  assert.match(await page.textContent('#timing'), /100,000 steps/);
  assert.equal(await page.isVisible('#stale-note'), false);
  const { page: other } = await open(await page.evaluate(() => location.href));
  assert.equal(await digest(other), await digest(page));
  assert.deepEqual(problems, []);
  await page.close();
  await other.close();
});

test('resizing or rotating keeps the clock and the plotted run', async () => {
  const { page, problems } = await open(`${origin}${BASE}`);
  const sum = await digest(page);
  for (const viewport of [{ width: 390, height: 844 }, { width: 844, height: 390 }, { width: 1400, height: 900 }]) {
    await page.setViewportSize(viewport);
    // The resize handler redraws after a debounce: wait for the charts to take the new width.
    await page.waitForFunction(() => Math.abs(document.querySelector('#states-grid .uplot').offsetWidth - document.querySelector('#states-grid .plot').clientWidth) < 30);
    await page.waitForTimeout(250);
    assert.equal(await page.textContent('#clock'), 't = 100.00 s / 100 s', JSON.stringify(viewport));
    assert.equal(await page.evaluate(() => document.getElementById('progress').value), 1);
    assert.equal(await digest(page), sum);
  }
  assert.deepEqual(problems, []);
  await page.close();
});

test('a link whose history exceeds the memory budget shows a message naming the fields; the page stays usable', async () => {
  const s = { horizon: 3600, dt: 0.0002, record_every: 1 };
  const { page, problems } = await open(`${origin}${BASE}#s=${encodeURIComponent(JSON.stringify(s))}`);
  const msg = await page.textContent('#messages');
  assert.match(msg, /`record_every`/);
  assert.match(msg, /horizon = 3600 s and dt = 0\.0002 s/);
  assert.match(msg, /must be in \[\d+, 1000000\]/);
  assert.match(msg, /512 MB/);
  assert.match(msg, /defaults/);
  assert.match(await page.textContent('#clock'), /t = 100\.00 s \/ 100 s/);
  // The JSON editor refuses the same history with the same message; the run stays.
  await openAll(page);
  const text = await page.inputValue(editor);
  await page.fill(editor, JSON.stringify({ ...JSON.parse(text), ...s }));
  await page.click('#btn-apply-json');
  await page.waitForFunction(() => /Scenario JSON: .*record_every/.test(document.getElementById('messages').textContent));
  assert.equal(await page.isVisible('#stale-note'), true);
  assert.match(await page.textContent('#clock'), /t = 100\.00 s \/ 100 s/);
  await page.click('#btn-revert-json');
  await setControl(page, 'seed', 3);
  assert.equal(await page.isVisible('#stale-note'), false);
  assert.match(await page.textContent('#timing'), /100,000 steps/);
  assert.deepEqual(problems, []);
  await page.close();
});

test('a trap of the WebAssembly core gives a message and the last valid run', async () => {
  const hash = '#s=' + encodeURIComponent(JSON.stringify({ horizon: 10, seed: 5 }));
  const { page, problems } = await open(`${origin}${BASE}${hash}`);
  const sum = await digest(page);
  await setControl(page, 'seed', 6);
  assert.notEqual(await digest(page), sum);
  // Any RuntimeError that escapes (as a trap inside a call into the core does).
  await page.evaluate(() => { Promise.reject(new WebAssembly.RuntimeError('unreachable')); });
  await page.waitForFunction(() => /internal error \(unreachable\)/.test(document.getElementById('messages').textContent));
  await waitDone(page);
  assert.match(await page.textContent('#clock'), /t = 10\.00 s/);
  assert.equal(await page.inputValue('[data-path="seed"]'), '6', 'back to the last valid run');
  // Still usable: a control change runs.
  await setControl(page, 'seed', 5);
  assert.equal(await digest(page), sum);
  assert.deepEqual(problems, []);
  await page.close();
});

test('phone-size run: plots drawn, transport reachable, no horizontal overflow', async () => {
  const { page, problems } = await open(`${origin}${BASE}`, { width: 390, height: 844 });
  const inks = await inkPerCanvas(page);
  assert.ok(inks.length >= 18, `canvases: ${inks.length}`);
  for (const c of inks) assert.ok(c.ink > 300, `blank canvas ${c.id}: ${c.ink}`);
  await setControl(page, 'seed', 2);
  assert.match(await page.textContent('#clock'), /t = 100\.00 s \/ 100 s/);
  const overflow = await page.evaluate(() => document.documentElement.scrollWidth - window.innerWidth);
  assert.ok(overflow <= 1, `horizontal overflow ${overflow}px`);
  // The first plot starts on the first screen; the play bar stays reachable at the bottom.
  assert.ok(await page.evaluate(() => document.getElementById('path3d').getBoundingClientRect().top) < 844);
  await page.evaluate(() => window.scrollTo(0, document.documentElement.scrollHeight));
  const bar = await page.evaluate(() => document.getElementById('btn-play').getBoundingClientRect());
  assert.ok(bar.top >= 0 && bar.bottom <= 844, `play button off screen after scrolling: ${JSON.stringify(bar)}`);
  // Touch targets of the play bar ≥ 44 px; one finger on the 3-D view scrolls the page.
  const small = await page.evaluate(() => [...document.querySelectorAll('#transport button, #transport select')]
    .filter((e) => e.offsetParent !== null && e.getBoundingClientRect().height < 44).map((e) => e.id || e.textContent));
  assert.deepEqual(small, []);
  assert.equal(await page.evaluate(() => getComputedStyle(document.getElementById('path3d')).touchAction), 'pan-x pan-y');
  // Headings do not skip a level; no two inputs share an accessible name.
  const levels = await page.evaluate(() => [...document.querySelectorAll('h1, h2, h3, h4, h5, h6')].map((h) => Number(h.tagName[1])));
  levels.reduce((prev, l) => { assert.ok(l <= prev + 1, `heading h${l} after h${prev}`); return l; }, 0);
  const names = await page.evaluate(() => [...document.querySelectorAll('#controls input, #controls select')]
    .map((e) => e.getAttribute('aria-label') || e.labels?.[0]?.textContent));
  const dup = names.filter((n, i) => names.indexOf(n) !== i);
  assert.deepEqual(dup, [], 'inputs with the same name');
  await page.screenshot({ path: path.join(shots, 'phone-run.png') });
  assert.deepEqual(problems, []);
  await page.close();
});

test('one case toggle hides a case in every plot and the 3-D path', async () => {
  const { page, problems } = await open(`${origin}${BASE}`);
  const off = () => page.evaluate(() => document.querySelectorAll('.u-legend .u-series.u-off').length);
  assert.equal(await off(), 0);
  // Case 2's colour (Okabe–Ito vermillion #D55E00) in the 3-D path, counted in one read-back
  // of a copy (repeated read-backs of the page's canvas warn).
  const vermillionOf = () => page.evaluate(() => {
    const src = document.getElementById('path3d');
    const c = document.createElement('canvas');
    c.width = src.width;
    c.height = src.height;
    const g = c.getContext('2d', { willReadFrequently: true });
    g.drawImage(src, 0, 0);
    const d = g.getImageData(0, 0, c.width, c.height).data;
    let n = 0;
    for (let i = 0; i < d.length; i += 4) if (Math.abs(d[i] - 213) < 12 && Math.abs(d[i + 1] - 94) < 12 && d[i + 2] < 20) n++;
    return n;
  });
  assert.ok(await vermillionOf() > 50, 'Case 2 is drawn in the 3-D path');
  await page.click('#key button[data-case="2"]');
  assert.equal(await page.getAttribute('#key button[data-case="2"]', 'aria-pressed'), 'false');
  // Case 2 is a series of the 6 state plots, the 9 θ̂ plots, the 2 error norms and the Lyapunov
  // plot, and two of the forecast-error plot (its forecast and its true-Θ anchor).
  assert.equal(await off(), 20);
  const left = await vermillionOf();
  assert.ok(left < 5, `Case 2 pixels left in the 3-D path: ${left}`);
  await page.click('#key button[data-case="2"]');
  assert.equal(await off(), 0);
  assert.deepEqual(problems, []);
  await page.close();
});

test('the page runs and embeds under its Content-Security-Policy with no violation', async () => {
  const { page, problems } = await open(`${origin}${BASE}`);
  const csp = await page.getAttribute('meta[http-equiv="Content-Security-Policy"]', 'content');
  assert.match(csp, /script-src 'self' 'wasm-unsafe-eval'/);
  assert.doesNotMatch(csp, /'unsafe-inline'|'unsafe-eval'|\*/);
  assert.equal(await page.locator('script:not([src])').count(), 0, 'no inline script');
  await setControl(page, 'seed', 4);
  await page.fill('#sweep-n', '2');
  await page.click('#btn-sweep');
  await page.waitForFunction(() => document.body.dataset.sweep === 'done', null, { timeout: 60000 });
  assert.deepEqual(await page.evaluate(() => globalThis.cloeTest.cspViolations), []);
  assert.deepEqual(problems, []);
  await page.close();
  // Embedded in another page, as the README's iframe snippet does.
  const host = await newPage({ width: 900, height: 700 });
  const hostProblems = [];
  host.on('console', (m) => { if (m.type() === 'error') hostProblems.push(m.text()); });
  await host.setContent(`<iframe src="${origin}${BASE}?embed=1&plots=path,theta" width="800" height="600" style="border:0"></iframe>`);
  const frame = await (await host.waitForSelector('iframe')).contentFrame();
  await frame.waitForFunction(() => document.body.dataset.state === 'done', null, { timeout: 30000 });
  assert.deepEqual(await frame.evaluate(() => globalThis.cloeTest.cspViolations), []);
  assert.equal(await frame.isVisible('#panel-theta'), true);
  assert.deepEqual(hostProblems, []);
  await host.close();
});

test('an 800×600 embed of two panels fits its frame; ?preset=NAME picks any preset', async () => {
  const { page, problems } = await open(`${origin}${BASE}?embed=1&plots=path,theta&preset=nine-case2`, { width: 800, height: 600 });
  assert.equal(await page.getAttribute('button[data-preset="nine-case2"]', 'aria-pressed'), 'true');
  assert.match(await page.textContent('#clock'), /\/ 200 s/);
  const fit = await page.evaluate(() => ({ h: document.documentElement.scrollHeight, w: document.documentElement.scrollWidth }));
  assert.ok(fit.h <= 600 && fit.w <= 800, `embed overflows its 800×600 frame: ${fit.w}×${fit.h}`);
  for (const sel of ['#panel-path', '#panel-theta', '#key', '#btn-play']) assert.equal(await page.isVisible(sel), true, sel);
  const inks = await inkPerCanvas(page);
  assert.equal(inks.length, 10, 'the path and nine θ̂ plots');
  for (const c of inks) assert.ok(c.ink > 200, `blank canvas ${c.id}: ${c.ink}`);
  await page.screenshot({ path: path.join(shots, 'embed-800x600.png') });
  await page.close();
  const { page: bad, problems: pb } = await open(`${origin}${BASE}?preset=nope`);
  assert.match(await bad.textContent('#messages'), /Ignored preset=nope/);
  assert.equal(await bad.getAttribute('button[data-preset="paper"]', 'aria-pressed'), 'true');
  assert.deepEqual(problems, []);
  assert.deepEqual(pb, []);
  await bad.close();
});

test('Copy link writes only what differs from the nearest preset; Embed writes the iframe snippet', async () => {
  const { page, problems } = await open(`${origin}${BASE}?preset=nine-case2`);
  await setControl(page, 'seed', 7);
  await page.evaluate(() => { navigator.clipboard.writeText = async (t) => { globalThis.copied = t; }; });
  await page.click('#btn-share');
  const link = await page.evaluate(() => globalThis.copied);
  const u = new URL(link);
  assert.equal(u.searchParams.get('preset'), 'nine-case2');
  assert.deepEqual(JSON.parse(decodeURIComponent(u.hash.slice(3))), { seed: 7 });
  assert.ok(link.length < 120, link);
  const { page: other, problems: po } = await open(link);
  assert.equal(await digest(other), await digest(page), 'the short link reproduces the run');
  assert.equal(await tableText(other), await tableText(page));
  await other.close();
  await page.click('#btn-embed');
  const snippet = await page.inputValue('#embed-snippet');
  assert.match(snippet, /^<iframe src="[^"]*\?embed=1&amp;plots=path%2Ctheta&amp;preset=nine-case2#s=[^"]*" width="800" height="600"/);
  await page.click('#embed-dialog label:has-text("tables") input');
  assert.match(await page.inputValue('#embed-snippet'), /plots=path%2Ctheta%2Ctables/);
  await page.click('.embed-close');
  // Exporting after a pause says the file is partial.
  await page.click('#btn-step');
  await csvOf(page);
  assert.match(await page.textContent('#messages'), /partial/);
  assert.deepEqual(problems, []);
  assert.deepEqual(po, []);
  await page.close();
});

test('the CSV of a worker run is written in a Web Worker with progress, equal to the main thread\'s', async () => {
  const hash = '#s=' + encodeURIComponent(JSON.stringify({ horizon: 60, seed: 3 }));
  const { page, problems } = await open(`${origin}${BASE}${hash}`);
  const { page: main, problems: pm } = await open(`${origin}${BASE}?workers=0${hash}`);
  const pending = csvOf(page);
  // The click returned at once: the button shows the export's progress while the worker runs.
  assert.match(await page.textContent('#btn-csv'), /^CSV \d+ %$/);
  assert.equal(await page.isDisabled('#btn-csv'), true);
  const csv = await pending;
  assert.equal(csv, await csvOf(main));
  assert.equal(csv.trim().split('\n').length, 1 + 60000 / 20 + 1, 'header and every recorded sample');
  await page.waitForFunction(() => document.getElementById('btn-csv').textContent === 'CSV');
  assert.equal(await page.isDisabled('#btn-csv'), false);
  assert.deepEqual(problems, []);
  assert.deepEqual(pm, []);
  await page.close();
  await main.close();
});

test('Table II shows the Cramér–Rao bound of the run, computed in a worker; kept for a seed change, recomputed for another drone', async () => {
  const { page, problems } = await open(`${origin}${BASE}#s=${encodeURIComponent(JSON.stringify({ horizon: 10 }))}`);
  await waitBound(page);
  assert.equal(await page.evaluate(() => document.body.dataset.bound), 'done');
  const status = () => page.textContent('#bound-status');
  assert.match(await status(), /smallest 1-σ error any unbiased estimator could reach from this run’s measurements/);
  const ms = Number(await page.getAttribute('#bound-status', 'data-bound-ms'));
  console.log(`# Cramér–Rao bound of 3 cases × 10 s in the page's worker: ${ms.toFixed(0)} ms`);
  const text = await tableText(page);
  assert.match(text, /CR σ % \(\|Θ̃\|\/σ\)/);
  // θ5…θ7 do not act without yaw motion: not identifiable; the others have σ and |Θ̃|/σ.
  assert.match(text, /not identifiable/);
  assert.match(text, /θ1 1\/m[^θ]*\d(\.\d+)?(e-?\d+)? \(\d[\d.e+-]*σ\)/);
  assert.doesNotMatch(text, /NaN|computing/);
  assert.match(await page.getAttribute('#tables th[title]', 'title'), /smallest 1-σ error any unbiased estimator/);
  // A seed change: the same drone, so the bound is kept and only |Θ̃|/σ recomputed.
  await setControl(page, 'seed', 4);
  await waitBound(page);
  assert.match(await status(), /kept from the previous run/);
  // Another drone (horizon): the bound is recomputed, never the old one shown meanwhile.
  await page.fill('[data-path="horizon"]', '12');
  await page.press('[data-path="horizon"]', 'Enter');
  await page.waitForFunction(() => document.body.dataset.state === 'done' && document.body.dataset.bound !== 'none');
  const during = await page.textContent('#tables');
  if (await page.evaluate(() => document.body.dataset.bound) === 'computing') assert.match(during, /computing…/);
  await waitBound(page);
  assert.doesNotMatch(await status(), /kept/);
  assert.match(await tableText(page), /t = 12\.00 s/);
  // Step: a partial run has no bound.
  await page.click('#btn-step');
  await page.waitForFunction(() => document.body.dataset.bound === 'none');
  assert.match(await status(), /once a run reaches its horizon/);
  assert.deepEqual(problems, []);
  await page.close();
});

test('your drone: the truth and the prior as physical quantities, in the URL; an invalid mass names plant.physical.mass', async () => {
  const { page, problems } = await open(`${origin}${BASE}#s=${encodeURIComponent(JSON.stringify({ horizon: 5 }))}`);
  assert.match(await page.textContent('#controls'), /The estimators only ever see the prior/);
  // The paper's drone is given as Θ: no physical fields until asked for.
  assert.equal(await page.locator('[data-path="plant.physical.mass"]').count(), 0);
  await page.click('#btn-robust');
  await waitDone(page);
  const hash = () => page.evaluate(() => JSON.parse(decodeURIComponent(location.hash.slice(3))));
  let s = await hash();
  assert.equal(s.prior_adapted, true);
  assert.ok(s.plant.physical && s.initial_estimate.physical, 'robust: a physical drone and prior');
  assert.equal(await page.inputValue('[data-path="initial_estimate.physical.mass"]'), String(s.initial_estimate.physical.mass));
  await setControl(page, 'horizon', 5);
  await setControl(page, 'plant.physical.mass', 0.7);
  await setControl(page, 'initial_estimate.physical.izz', 0.03);
  s = await hash();
  assert.equal(s.plant.physical.mass, 0.7);
  assert.equal(s.initial_estimate.physical.izz, 0.03);
  const tables = await tableText(page);
  const sel = '[data-path="plant.physical.mass"]';
  await page.fill(sel, '-1');
  await page.press(sel, 'Enter');
  await page.waitForFunction(() => document.querySelector('[aria-invalid="true"]'));
  const msg = await page.textContent('#messages');
  assert.match(msg, /plant\.physical\.mass/);
  assert.match(msg, /True drone \(simulated\): mass m \(kg\): must be .*\(0, /);
  assert.match(await page.textContent('#controls .field-error'), /mass/);
  assert.equal(await tableText(page), tables, 'the last valid run stays');
  assert.equal((await hash()).plant.physical.mass, 0.7, 'the URL keeps the valid scenario');
  await page.fill(sel, 'abc');
  await page.press(sel, 'Enter');
  await page.waitForFunction(() => /is not a finite number/.test(document.getElementById('messages').textContent));
  assert.match(await page.textContent('#messages'), /plant\.physical\.mass/);
  assert.deepEqual(problems, []);
  await page.close();
});

test('the drone family runs in a worker with progress and a table; bad sizes name the field; Stop ends it', async () => {
  const { page, problems } = await open(`${origin}${BASE}#s=${encodeURIComponent(JSON.stringify({ horizon: 5 }))}`);
  await page.fill('#family-drones', '2');
  await page.click('#btn-family');
  // The page keeps handling input meanwhile.
  await page.click('#btn-step');
  await page.waitForFunction(() => document.body.dataset.family === 'done', null, { timeout: 60000 });
  const text = await page.textContent('#family-table');
  assert.match(text, /Case 1 physics: \|Θ̃ₖ\| % over 2 runs/);
  assert.match(text, /Case 3 nested admittance/);
  assert.match(text, /The drones: true \(prior\)/);
  assert.match(text, /Largest roll\/pitch of any drone that did not diverge: \d+\.\d°/);
  assert.doesNotMatch(text, /NaN|undefined/);
  // The second-half trajectory table: one row per case, median / worst per coordinate.
  const late = await page.$$eval('#family-late tbody tr', (rs) => rs.map((r) => [...r.cells].map((c) => c.textContent)));
  assert.equal(late.length, 3);
  for (const r of late) {
    assert.equal(r.length, 7);
    for (const v of r.slice(1)) assert.match(v, /^[\d.e+-]+ \/ [\d.e+-]+$/, `second-half cell ${v} of ${r}`);
  }
  const per = Number(await page.getAttribute('#family-status', 'data-ms-per-run'));
  console.log(`# family in the page's worker: ${per.toFixed(0)} ms per run (3 cases × 5 s)`);
  assert.match(await page.textContent('#family-status'), /2 runs in [\d.]+ s/);
  await page.locator('#panel-family').screenshot({ path: path.join(shots, 'family.png') });
  // A bad size: the core's message names the field and its range.
  await page.fill('#family-drones', '0');
  await page.click('#btn-family');
  await page.waitForFunction(() => document.body.dataset.family === 'error');
  assert.match(await page.textContent('#family-status'), /Drones: must be an integer in \[1, 50\], got 0/);
  assert.equal(await page.getAttribute('#family-drones', 'aria-invalid'), 'true');
  // Stop: a long family ends at once and the panel is ready again.
  await page.fill('#family-drones', '50');
  await page.fill('#family-seeds', '10');
  await page.click('#btn-family');
  // Working, with no fraction yet: the bar is indeterminate, not stuck at 0.
  assert.equal(await page.evaluate(() => document.getElementById('family-progress').matches(':indeterminate')), true);
  await page.waitForFunction(() => Number(document.getElementById('family-progress').value) > 0, null, { timeout: 60000 });
  await page.click('#btn-family-stop');
  assert.equal(await page.evaluate(() => document.body.dataset.family), 'stopped');
  assert.match(await page.textContent('#family-status'), /stopped/);
  assert.equal(await page.isEnabled('#btn-family'), true);
  assert.equal(await page.isDisabled('#btn-family-stop'), true);
  assert.match(await page.textContent('#family-table'), /over \d+ runs/);
  assert.deepEqual(problems, []);
  await page.close();
});

test('the drone family with the Cramér–Rao bound: the bound columns, its work in the progress, Stop within a bound', async () => {
  const { page, problems } = await open(`${origin}${BASE}#s=${encodeURIComponent(JSON.stringify({ horizon: 5 }))}`);
  await page.fill('#family-drones', '2');
  await page.check('#family-crlb');
  await page.click('#btn-family');
  await page.waitForFunction(() => document.body.dataset.family === 'done', null, { timeout: 60000 });
  const text = await page.textContent('#family-table');
  assert.match(text, /Case 1 physics: \|Θ̃ₖ\| % over 2 runs/);
  assert.doesNotMatch(text, /NaN|undefined|null/);
  // Every case's table has the bound's columns; θ1 (identifiable in every run) has a number
  // and its median and worst |Θ̃|/σ, the worst not below the median.
  const cases = await page.$$eval('#family-table table', (ts) => ts.filter((t) => /^Case /.test(t.caption.textContent)).map((t) => ({
    head: [...t.tHead.rows[0].cells].map((c) => c.textContent),
    theta1: [...t.tBodies[0].rows[0].cells].map((c) => c.textContent),
  })));
  assert.equal(cases.length, 3);
  for (const c of cases) {
    // The paper's laws have no prior covariance: no posterior column.
    assert.deepEqual(c.head.slice(4), ['bound σ % median', '|Θ̃|/σ median', 'mean', '|Θ̃|/σ worst']);
    assert.match(c.theta1[4], /^\d[\d.e+-]*$/, `θ1 bound: ${c.theta1}`);
    const [med, mean, worst] = [c.theta1[5], c.theta1[6], c.theta1[7]].map((v) => Number(v.replace(/σ$/, '')));
    assert.ok(Number.isFinite(med) && worst >= med && worst >= mean, `θ1 efficiency: ${c.theta1}`);
  }
  const status = await page.textContent('#family-status');
  assert.match(status, /^2 runs and 2 bounds in [\d.]+ s \([\d.]+ s per run, [\d.]+ s per bound\)$/);
  const perBound = Number(await page.getAttribute('#family-status', 'data-ms-per-bound'));
  const perRun = Number(await page.getAttribute('#family-status', 'data-ms-per-run'));
  assert.ok(perBound > 0 && perRun > 0);
  console.log(`# family's bound in the page's worker: ${perBound.toFixed(0)} ms per drone, ${perRun.toFixed(0)} ms per run (3 cases × 5 s)`);
  await page.locator('#panel-family').screenshot({ path: path.join(shots, 'family-crlb.png') });
  // Unticked: the table without the bound.
  await page.uncheck('#family-crlb');
  await page.fill('#family-drones', '1');
  await page.click('#btn-family');
  await page.waitForFunction(() => document.body.dataset.family === 'done', null, { timeout: 60000 });
  assert.doesNotMatch(await page.textContent('#family-table'), /bound σ|\|Θ̃\|\/σ/);
  assert.match(await page.textContent('#family-status'), /^1 run in /);
  assert.deepEqual(problems, []);
  await page.close();
  // Stop while a bound is being computed (before any run; 40 s flights, so that a bound lasts
  // several progress messages): its work shows in the progress, and Stop ends it at once.
  const second = await open(`${origin}${BASE}#s=${encodeURIComponent(JSON.stringify({ horizon: 40 }))}`);
  const p2 = second.page;
  await p2.check('#family-crlb');
  await p2.fill('#family-drones', '50');
  await p2.fill('#family-seeds', '10');
  await p2.click('#btn-family');
  await p2.waitForFunction(() => /^bound of drone 0: \d+ %; 0\/500 runs, 0\/50 bounds/.test(document.getElementById('family-status').textContent), null, { timeout: 60000 });
  const progress = await p2.evaluate(() => document.getElementById('family-progress').value);
  assert.ok(progress > 0 && progress < 1 / 550, `progress ${progress}`);
  await p2.click('#btn-family-stop');
  assert.equal(await p2.evaluate(() => document.body.dataset.family), 'stopped');
  const stopped = await p2.textContent('#family-status');
  assert.match(stopped, /stopped/);
  assert.equal(await p2.isEnabled('#btn-family'), true);
  assert.equal(await p2.isDisabled('#btn-family-stop'), true);
  await p2.waitForTimeout(300);
  assert.equal(await p2.textContent('#family-status'), stopped, 'nothing arrives after Stop');
  assert.deepEqual(second.problems, []);
  await p2.close();
});

test('the drone family in a world that is not the model (the reality box, as cloe family --reality)', async () => {
  const { page, problems } = await open(`${origin}${BASE}#s=${encodeURIComponent(JSON.stringify({ horizon: 2 }))}`);
  await page.fill('#family-drones', '1');
  await page.fill('#family-seeds', '1');
  await page.check('#family-reality');
  await page.click('#btn-family');
  await page.waitForFunction(() => document.body.dataset.family === 'done', null, { timeout: 120000 });
  assert.match(await page.textContent('#family-summary'), /a world of its own/);
  assert.doesNotMatch(await page.textContent('#family-table'), /NaN|undefined/);
  // Unticked: the model class again, and the summary says nothing of a world.
  await page.uncheck('#family-reality');
  await page.click('#btn-family');
  await page.waitForFunction(() => document.body.dataset.family === 'done', null, { timeout: 120000 });
  assert.doesNotMatch(await page.textContent('#family-summary'), /world of its own/);
  assert.deepEqual(problems, []);
  await page.close();
});

test('a scenario that holds g (robust with prior_sd_g 0) shows θ9 as held in the family, its bound columns and the sweep', async () => {
  // Holding g is a user's choice (the robust preset estimates it): θ̂9 at the prior's g in
  // every case, no error, no bound, and the page says it is held by choice.
  const held = { gauss_newton: { prior_sd_g: 0 } };
  const cases = { physics: { law: held }, admittance: { law: held }, nested: { law: held } };
  const { page, problems } = await open(`${origin}${BASE}?preset=robust#s=${encodeURIComponent(JSON.stringify({ horizon: 2, cases }))}`);
  await page.fill('#family-drones', '1');
  await page.fill('#family-seeds', '1');
  await page.check('#family-crlb');
  await page.click('#btn-family');
  await page.waitForFunction(() => document.body.dataset.family === 'done', null, { timeout: 120000 });
  const rows = await page.$$eval('#family-table table', (ts) => ts.filter((t) => /^Case /.test(t.caption.textContent)).map((t) => ({
    theta1: [...t.tBodies[0].rows[0].cells].map((c) => c.textContent),
    theta9: [...t.tBodies[0].rows[8].cells].map((c) => c.textContent),
  })));
  assert.equal(rows.length, 3);
  for (const r of rows) {
    assert.equal(r.theta9[4], 'held (user’s choice)', `θ9's bound cells: ${r.theta9}`);
    assert.notEqual(r.theta1[4], 'held (user’s choice)', `θ1 is estimated: ${r.theta1}`);
    // The mean beside the median, and the posterior bound (the laws have a prior covariance).
    assert.equal(r.theta1.length, 9, `θ1's cells: ${r.theta1}`);
  }
  await page.fill('#sweep-n', '2');
  await page.click('#btn-sweep');
  await page.waitForFunction(() => document.body.dataset.sweep === 'done', null, { timeout: 120000 });
  const sweep = await page.$$eval('#sweep-table table', (ts) => ts.map((t) => [...t.tBodies[0].rows[8].cells].map((c) => c.textContent)));
  assert.ok(sweep.length >= 3);
  for (const r of sweep) assert.equal(r[1], 'held (user’s choice)', `sweep θ9: ${r}`);
  assert.deepEqual(problems, []);
  await page.close();
});

test('a drone whose every case diverges early (g = 900 m/s² in the drone panel) ends with messages, not a stuck page', async () => {
  const drone = { mass: 0.56, drag: 0.1, ixx: 0.0142, iyy: 0.0142, izz: 0.0284, g: 900 };
  const { page, problems } = await open(`${origin}${BASE}#s=${encodeURIComponent(JSON.stringify({ horizon: 5, plant: { physical: drone } }))}`);
  // Case 2 runs alone on its worker and stops before the other worker's cases do.
  const msg = await page.textContent('#messages');
  for (const n of [1, 2, 3]) assert.match(msg, new RegExp(`Case ${n} [a-z ]+ diverged at t = `));
  assert.equal(await page.getAttribute('#timing', 'data-mode'), '2 workers');
  assert.equal(await page.inputValue('[data-path="plant.physical.g"]'), '900');
  const text = await tableText(page);
  assert.match(text, /\(diverged\)/);
  assert.doesNotMatch(text, /NaN/);
  assert.deepEqual(problems, []);
  await page.close();
});

test('the compare preset shows the Kalman comparators (Cases 4 and 5) beside the three cases, each with its toggle', async () => {
  const { page, problems } = await open(`${origin}${BASE}?preset=compare&workers=0`);
  await waitDone(page);
  const keys = await page.$$eval('#key button[data-case]', (bs) => bs.map((b) => b.dataset.case));
  assert.deepEqual(keys, ['1', '2', '3', '4', '5']);
  const head = await page.$$eval('#tables th', (ths) => ths.map((t) => t.textContent.trim()));
  assert.ok(head.includes('Case 4') && head.includes('Case 5'), `table columns: ${head.join(', ')}`);
  // A Kalman case toggles like the others: its series in the 6 state plots, 9 θ̂ plots, the 2
  // error norms and the Lyapunov (NEES) plot, and two of the forecast-error plot.
  const off = () => page.evaluate(() => document.querySelectorAll('.u-legend .u-series.u-off').length);
  await page.click('#key button[data-case="5"]');
  assert.equal(await off(), 20);
  await page.click('#key button[data-case="5"]');
  assert.equal(await off(), 0);
  assert.deepEqual(problems, []);
  await page.close();
});

test('forecasts and intent-change alarms of the run appear as tables when the scenario has them', async () => {
  const s = {
    horizon: 12,
    forecast: { enabled: true, every: 1, horizons: [1, 2], start: 4 },
    alarm: { enabled: true, start: 5 },
    reference: { switch: { at: 8, position: { hover: [0, 0, 1] } } },
  };
  const { page, problems } = await open(`${origin}${BASE}#s=${encodeURIComponent(JSON.stringify(s))}`);
  await waitDone(page);
  const text = await tableText(page);
  assert.match(text, /Forecasts: RMS of the position error/);
  assert.match(text, /Intent-change alarm/);
  // One forecast row per case and horizon, each with numbers (no NaN).
  const rows = await page.$$eval('#tables table', (ts) => {
    const t = ts.find((x) => /Forecasts/.test(x.textContent));
    return [...t.querySelectorAll('tbody tr')].map((r) => [...r.children].map((c) => c.textContent));
  });
  assert.equal(rows.length, 3 * 2);
  for (const r of rows) assert.match(r[2], /^\d+\.\d{4}$/, `forecast cell ${r[2]}`);
  assert.doesNotMatch(text, /NaN/);
  assert.deepEqual(problems, []);
  await page.close();
});

/** The scenario in the page's URL (`#s=`, the complete normalized scenario). */
const hashOf = (page) => page.evaluate(() => JSON.parse(decodeURIComponent(location.hash.slice(3))));

/** The rows (cell texts) of the table of `#tables` whose caption matches `re`, or null. */
const tableRows = (page, re) => page.$$eval('#tables table', (ts, src) => {
  const t = ts.find((x) => new RegExp(src).test(x.querySelector('caption')?.textContent ?? ''));
  return t ? [...t.querySelectorAll('tbody tr')].map((r) => [...r.children].map((c) => c.textContent)) : null;
}, re.source);

/** `cloe run --json` of `scenario` (the native CLI, built by scripts/test.sh), with `extra` options. */
function cliRun(scenario, extra = []) {
  const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'cloe-e2e-'));
  const file = path.join(dir, 'scenario.json');
  fs.writeFileSync(file, JSON.stringify(scenario));
  try {
    return JSON.parse(execFileSync(path.join(root, 'target/release/cloe'), ['run', '--config', file, '--json', ...extra], { encoding: 'utf8', maxBuffer: 1 << 26, stdio: ['ignore', 'pipe', 'ignore'] }));
  } finally {
    fs.rmSync(dir, { recursive: true, force: true });
  }
}

test('the payload preset shows the tracking of the drone’s parameter change, equal to cloe run --json', async () => {
  // The payload drop moved to t = 12 s of a 25 s run (short for the test).
  const events = [{ at: 12, scale: { mass: 0.7, ixx: 0.7, iyy: 0.7, izz: 0.7 } }];
  const { page, problems } = await open(`${origin}${BASE}?preset=payload#s=${encodeURIComponent(JSON.stringify({ horizon: 25, plant: { events } }))}`);
  const rows = await tableRows(page, /^Tracking of the drone’s parameter changes/);
  assert.ok(rows, 'a tracking table');
  const cli = cliRun(await hashOf(page)).tracking;
  const want = cli.flatMap((e) => e.cases.flatMap((c) => c.params.map((p) => [
    `Event ${e.event + 1}: step at ${e.start} s`, `Case ${c.case}`, p.theta,
    p.recovery_s == null ? 'not recovered' : p.recovery_s.toFixed(2), p.peak_error_pct.toFixed(2), p.integrated_error_pct_s.toFixed(2)])));
  assert.ok(want.length >= 5, 'mass and inertias changed: θ1…θ5 at least');
  assert.deepEqual(rows.map((r) => [r[0], r[1], Number(/^θ(\d)/.exec(r[2])[1]), r[4], r[5], r[6]]), want);
  for (const r of rows) assert.match(r[3], /^-?\d+\.\d+ → -?\d+\.\d+$/);
  // Without events, no tracking table.
  const other = await open(`${origin}${BASE}?preset=payload#s=${encodeURIComponent(JSON.stringify({ horizon: 5, plant: { events: [] } }))}`);
  assert.equal(await tableRows(other.page, /^Tracking/), null);
  assert.deepEqual([...problems, ...other.problems], []);
  await other.page.close();
  await page.close();
});

test('controls of forecasts, alarm and drone changes: in the URL, restored on reload, reflected by the run; errors name the field', async () => {
  const { page, problems } = await open(`${origin}${BASE}#s=${encodeURIComponent(JSON.stringify({ horizon: 12 }))}`);
  const openSection = (title) => page.evaluate((t) => [...document.querySelectorAll('#controls details')].find((d) => d.querySelector('summary').textContent.startsWith(t)).open = true, title);
  await openSection('Forecasts');
  await openSection('Intent-change alarm');
  await openSection('Drone changes');
  assert.equal((await hashOf(page)).forecast, undefined, 'defaults: not in the scenario');
  assert.equal(await tableRows(page, /^Forecasts/), null);
  // Forecasts on: from the core's defaults, starting at half the 12 s horizon.
  await page.check('[data-path="forecast.enabled"]');
  await waitDone(page);
  assert.deepEqual((await hashOf(page)).forecast, { enabled: true, every: 1, horizons: [1, 2, 5], start: 6 });
  await setControl(page, 'forecast.horizons', '1, 3');
  await setControl(page, 'forecast.every', 0.5);
  assert.deepEqual((await hashOf(page)).forecast, { enabled: true, every: 0.5, horizons: [1, 3], start: 6 });
  let rows = await tableRows(page, /^Forecasts/);
  assert.deepEqual(rows.map((r) => [r[0], r[1]]), [1, 2, 3].flatMap((n) => [[`Case ${n}`, '1'], [`Case ${n}`, '3']]));
  // Issued at 6, 6.5, … s and scored when due before the 12 s horizon (one due at exactly
  // 12 s is not: the run's last step starts before it): 6 at 3 s (6.0 … 8.5 s), 10 at 1 s (6.0 … 10.5 s).
  assert.deepEqual([rows[0][5], rows[1][5]], ['10', '6']);
  // A bad list item and a decreasing list: messages naming the field; the URL keeps the valid scenario.
  await setControl(page, 'forecast.horizons', '1, x');
  assert.match(await page.textContent('#messages'), /Forecasts: horizons \(s, comma list\): item 2, “x”, is not a finite number.*\(scenario field forecast\.horizons\)/);
  await setControl(page, 'forecast.horizons', '3, 1');
  assert.match(await page.textContent('#messages'), /forecast\.horizons\[1\].*must increase/);
  assert.deepEqual((await hashOf(page)).forecast.horizons, [1, 3]);
  await setControl(page, 'forecast.horizons', '1, 3');
  // The alarm: on, a threshold and a window; its table appears.
  await page.check('[data-path="alarm.enabled"]');
  await waitDone(page);
  await setControl(page, 'alarm.threshold', 6);
  await setControl(page, 'alarm.window', 0.4);
  await setControl(page, 'alarm.start', 5);
  const alarm = (await hashOf(page)).alarm;
  assert.deepEqual([alarm.enabled, alarm.threshold, alarm.window, alarm.start], [true, 6, 0.4, 5]);
  assert.ok(await tableRows(page, /^Intent-change alarm/), 'an alarm table');
  await setControl(page, 'alarm.threshold', 0.5);
  assert.match(await page.textContent('#messages'), /Alarm: threshold \(× baseline\): must be .*\(scenario field alarm\.threshold\)/);
  await setControl(page, 'alarm.threshold', 6);
  // A drone change: a step, then its mass factor; the tracking table follows.
  await page.click('[data-add-event="step"]');
  await waitDone(page);
  assert.deepEqual((await hashOf(page)).plant.events, [{ at: 6, scale: { mass: 0.7 } }]);
  await setControl(page, 'plant.events[0].scale.mass', 0.8);
  await setControl(page, 'plant.events[0].scale.drag', 1.2);
  await setControl(page, 'plant.events[0].at', 4);
  assert.deepEqual((await hashOf(page)).plant.events, [{ at: 4, scale: { mass: 0.8, drag: 1.2 } }]);
  rows = await tableRows(page, /^Tracking/);
  // Mass and drag changed: θ1 = 1/m and θ2 = A/m, for each of the three cases.
  assert.deepEqual(rows.map((r) => [r[0], r[1], r[2].split(' ')[0]]), [1, 2, 3].flatMap((n) => [['Event 1: step at 4 s', `Case ${n}`, 'θ1'], ['Event 1: step at 4 s', `Case ${n}`, 'θ2']]));
  await setControl(page, 'plant.events[0].scale.drag', -1);
  assert.match(await page.textContent('#messages'), /Event 1: drag factor: must be .*\[0, 100\].*\(scenario field plant\.events\[0\]\.scale\.drag\)/);
  await setControl(page, 'plant.events[0].scale.drag', 1.2);
  await page.click('[data-add-event="ramp"]');
  await waitDone(page);
  const ramp = (await hashOf(page)).plant.events[1];
  assert.ok(ramp.from >= 4 && ramp.to > ramp.from && ramp.to <= 12 && ramp.scale.drag === 1.5, JSON.stringify(ramp));
  assert.doesNotMatch(await page.textContent('#tables'), /NaN|undefined/);
  // Reload: the controls and the run come back from the URL.
  const before = { hash: await hashOf(page), tables: await tableText(page), digest: await digest(page) };
  await page.reload();
  await waitDone(page);
  assert.deepEqual(await hashOf(page), before.hash);
  assert.equal(await tableText(page), before.tables);
  assert.equal(await digest(page), before.digest);
  assert.equal(await page.inputValue('[data-path="forecast.horizons"]'), '1, 3');
  assert.equal(await page.inputValue('[data-path="alarm.threshold"]'), '6');
  assert.equal(await page.inputValue('[data-path="plant.events[0].scale.mass"]'), '0.8');
  assert.equal(await page.inputValue('[data-path="plant.events[0].scale.ixx"]'), '');
  assert.equal(await page.isChecked('[data-path="forecast.enabled"]'), true);
  // Remove both events: no tracking table, no events in the URL.
  await openSection('Drone changes');
  await page.click('button[aria-label="Remove event 2"]');
  await waitDone(page);
  await page.click('button[aria-label="Remove event 1"]');
  await waitDone(page);
  assert.equal((await hashOf(page)).plant.events, undefined);
  assert.equal(await tableRows(page, /^Tracking/), null);
  assert.deepEqual(problems, []);
  await page.close();
});

test('the intent-change control: the preset’s switch, in the URL, restored on reload, reflected by the alarm table; off = absent; errors name the field', async () => {
  const { page, problems } = await open(`${origin}${BASE}?preset=intent`);
  const openSection = (title) => page.evaluate((t) => [...document.querySelectorAll('#controls details')].find((d) => d.querySelector('summary').textContent.startsWith(t)).open = true, title);
  const hover = () => Promise.all([0, 1, 2].map((i) => page.inputValue(`[data-path="reference.switch.position.hover[${i}]"]`)));
  await openSection('Intent change');
  // The preset's switch: at 60 s to a hover at (−2, 0, 2) m.
  assert.equal(await page.isChecked('[data-path="reference.switch"]'), true);
  assert.equal(await page.inputValue('[data-path="reference.switch.at"]'), '60');
  assert.equal(await page.inputValue('[data-path="reference.switch.position"]'), 'hover');
  assert.deepEqual(await hover(), ['-2', '0', '2']);
  // A short flight: the switch at 8 s of 12 s, the alarm armed from 5 s.
  await setControl(page, 'reference.switch.at', 8);
  assert.equal((await hashOf(page)).reference.switch.at, 8);
  await setControl(page, 'horizon', 12);
  await setControl(page, 'alarm.start', 5);
  await setControl(page, 'reference.switch.position.hover[2]', 1.5);
  assert.deepEqual((await hashOf(page)).reference.switch, { at: 8, position: { hover: [-2, 0, 1.5] } });
  // Reload: the control and the run come back from the URL.
  const before = { hash: await hashOf(page), tables: await tableText(page), digest: await digest(page) };
  await page.reload();
  await waitDone(page);
  assert.deepEqual(await hashOf(page), before.hash);
  assert.equal(await tableText(page), before.tables);
  assert.equal(await digest(page), before.digest);
  assert.equal(await page.inputValue('[data-path="reference.switch.at"]'), '8');
  assert.deepEqual(await hover(), ['-2', '0', '1.5']);
  // The alarm table: the switch at 8 s on every case, monitored from 5 s to it, as cloe run --json says.
  let rows = await tableRows(page, /^Intent-change alarm/);
  assert.deepEqual(rows.map((r) => [r[0], r[2], r[5]]), [1, 2, 3].map((n) => [`Case ${n}`, '8', (3 / 3600).toFixed(3)]));
  const cli = cliRun(await hashOf(page)).cases;
  assert.deepEqual(rows.map((r) => [r[1], r[3]]), cli.map((c) => [String(c.alarm.times.length), c.alarm.detection_delay_s == null ? '–' : c.alarm.detection_delay_s.toFixed(3)]));
  assert.ok(cli.every((c) => c.alarm.switch_at === 8) && cli.some((c) => c.alarm.detection_delay_s > 0), JSON.stringify(cli.map((c) => c.alarm)));
  // The preset holds each case's estimates from its first alarm (none without one), at the
  // times the CLI gives.
  assert.equal((await hashOf(page)).alarm.hold, true);
  assert.ok(cli.some((c) => c.estimates_held_at >= 8));
  for (const c of cli) assert.equal(c.estimates_held_at ?? null, c.alarm.times[0] ?? null, JSON.stringify(c.alarm));
  assert.deepEqual(rows.map((r) => r[6]), cli.map((c) => (c.estimates_held_at == null ? '–' : c.estimates_held_at.toFixed(3))));
  // A switch beyond the horizon: the core's message naming the field; the URL keeps the valid switch.
  await setControl(page, 'reference.switch.at', 20);
  assert.match(await page.textContent('#messages'), /Intent change: switch at T \(s\): .*\(scenario field reference\.switch\.at\)/);
  assert.equal(await page.getAttribute('[data-path="reference.switch.at"]', 'aria-invalid'), 'true');
  assert.equal((await hashOf(page)).reference.switch.at, 8);
  await setControl(page, 'reference.switch.at', 8);
  assert.doesNotMatch(await page.textContent('#messages'), /reference\.switch/);
  // The paper's circle as the new reference: no hover fields.
  await page.selectOption('[data-path="reference.switch.position"]', 'paper');
  await waitDone(page);
  assert.equal((await hashOf(page)).reference.switch.position, 'paper');
  assert.equal(await page.$('[data-path="reference.switch.position.hover[0]"]'), null);
  // Off: no switch in the scenario, the alarm table has no switch time.
  await page.uncheck('[data-path="reference.switch"]');
  await waitDone(page);
  assert.equal('switch' in (await hashOf(page)).reference, false);
  assert.equal(await page.$('[data-path="reference.switch.at"]'), null);
  rows = await tableRows(page, /^Intent-change alarm/);
  assert.deepEqual(rows.map((r) => r[2]), ['–', '–', '–']);
  assert.doesNotMatch(await page.textContent('#tables'), /NaN|undefined/);
  // Still off after a reload: the URL no longer names the preset whose switch it removed.
  assert.equal(new URL(page.url()).searchParams.get('preset'), null);
  await page.reload();
  await waitDone(page);
  assert.equal('switch' in (await hashOf(page)).reference, false);
  assert.equal(await page.isChecked('[data-path="reference.switch"]'), false);
  assert.deepEqual(problems, []);
  await page.close();
});

test('the forecast error against horizon: the core’s RMS per case and its two anchors; ?embed=1&plots=forecast shows it alone', async () => {
  const s = { horizon: 12, forecast: { enabled: true, every: 0.5, horizons: [0.5, 1, 2], start: 4 } };
  const { page, problems } = await open(`${origin}${BASE}?embed=1&plots=forecast#s=${encodeURIComponent(JSON.stringify(s))}`, { width: 800, height: 600 });
  const shown = await page.$$eval('[data-plot]', (ps) => ps.filter((p) => !p.hidden).map((p) => p.dataset.plot));
  assert.deepEqual(shown, ['forecast']);
  const inks = await inkPerCanvas(page);
  assert.equal(inks.length, 1, 'one chart');
  assert.ok(inks[0].ink > 2000, `forecast chart ink ${inks[0].ink}`);
  // The plotted numbers are the core's, bit for bit (cloe run --json of the same scenario).
  const data = await page.evaluate(() => globalThis.cloeTest.forecastPlot());
  const cli = cliRun(await hashOf(page));
  assert.deepEqual(data[0], [0.5, 1, 2]);
  const want = cli.cases.flatMap((c) => [c.forecast.map((h) => h.rms_position_m), c.forecast.map((h) => h.rms_position_true_theta_m)]);
  want.push(cli.cases[0].forecast.map((h) => h.rms_position_constant_velocity_m));
  assert.deepEqual(data.slice(1), want);
  assert.equal(data.length, 1 + 3 * 2 + 1, 'horizons, 3 cases × (forecast, true Θ), constant velocity');
  for (const series of data.slice(1)) for (const v of series) assert.ok(Number.isFinite(v) && v > 0, JSON.stringify(series));
  await page.screenshot({ path: path.join(shots, 'embed-forecast-800x600.png') });
  // Without forecasts: no chart, a note saying how to turn them on.
  const other = await open(`${origin}${BASE}?embed=1&plots=forecast#s=${encodeURIComponent(JSON.stringify({ horizon: 3 }))}`, { width: 800, height: 600 });
  assert.equal((await inkPerCanvas(other.page)).length, 0);
  assert.match(await other.page.textContent('#forecast-note'), /no forecasts: turn them on under “Forecasts”/);
  assert.deepEqual([...problems, ...other.problems], []);
  await other.page.close();
  await page.close();
});

test('forecast ghost curves on the 3-D path: each shown case’s latest forecast at or before the playhead', async () => {
  const s = { horizon: 20, forecast: { enabled: true, every: 1, horizons: [1, 3], start: 4 } };
  const { page, problems } = await open(`${origin}${BASE}?plots=path#s=${encodeURIComponent(JSON.stringify(s))}`);
  const ghosts = () => page.evaluate(() => globalThis.cloeTest.ghosts());
  // At the end of the run (t = 20 s) the latest forecast was issued at 19 s.
  assert.deepEqual(await ghosts(), [1, 2, 3].map((n) => `Case ${n} ${['physics', 'admittance', 'nested admittance'][n - 1]} forecast from t = 19 s`));
  assert.match(await page.textContent('#path-note'), /issued at t = 19 s, 3 s ahead/);
  const withGhosts = await canvasHash(page, '#path3d');
  await page.locator('#panel-path').screenshot({ path: path.join(shots, 'path-forecast.png') });
  // A hidden case has no ghost.
  await page.click('#key button[data-case="2"]');
  assert.equal((await ghosts()).length, 2);
  await page.click('#key button[data-case="2"]');
  // Stepping from the start: the ghost follows the playhead (4.5 s: the forecast of 4 s).
  await page.click('#btn-reset');
  for (let i = 0; i < 45; i++) await page.click('#btn-step');
  await page.waitForFunction(() => /t = 4\.50 s/.test(document.getElementById('clock').textContent));
  assert.ok((await ghosts()).every((g) => / from t = 4 s$/.test(g)), JSON.stringify(await ghosts()));
  // The same run without forecasts draws the same flight without them.
  const other = await open(`${origin}${BASE}?plots=path#s=${encodeURIComponent(JSON.stringify({ horizon: 20 }))}`);
  assert.deepEqual(await other.page.evaluate(() => globalThis.cloeTest.ghosts()), []);
  assert.notEqual(await canvasHash(other.page, '#path3d'), withGhosts);
  assert.equal(await other.page.textContent('#path-note'), '');
  assert.deepEqual([...problems, ...other.problems], []);
  await other.page.close();
  await page.close();
});

test('the truth table shows the second half (t ≥ horizon/2) beside the whole run, as the core computes it', async () => {
  const { page, problems } = await open(`${origin}${BASE}`);
  await waitDone(page);
  const scenario = await hashOf(page);
  const native = cliRun(scenario);
  const head = await page.$$eval('#tables table', (ts) => {
    const t = ts.find((x) => /Against the true state/.test(x.querySelector('caption')?.textContent ?? ''));
    return [...t.querySelectorAll('thead th')].map((c) => c.textContent);
  });
  const half = native.horizon / 2;
  const cases = native.cases;
  assert.deepEqual(head.slice(2 + cases.length), cases.map((c) => `Case ${c.case}, t ≥ ${+half.toFixed(2)} s`));
  const rows = await tableRows(page, /Against the true state/);
  assert.equal(rows.length, 6);
  rows.forEach((r, i) => {
    cases.forEach((c, j) => {
      const late = `${c.rms_error_vs_truth_late[i].toFixed(4)} (${c.noise_attenuation_late[i].toFixed(3)})`;
      assert.equal(r[2 + cases.length + j], late, `coordinate ${i}, Case ${c.case}`);
      const whole = `${c.rms_error_vs_truth[i].toFixed(4)} (${c.noise_attenuation[i].toFixed(3)})`;
      assert.equal(r[2 + j], whole, `coordinate ${i}, Case ${c.case}, whole run`);
    });
  });
  // Past the transient the paper's Case 1 model is closer to the truth than over the whole run.
  assert.ok(cases[0].noise_attenuation_late[2] < cases[0].noise_attenuation[2]);
  assert.deepEqual(problems, []);
  await page.close();
});

test('Back after a preset returns to the scenario before; a change of only the hash applies its scenario', async () => {
  const { page, problems } = await open(`${origin}${BASE}`);
  const paper = await digest(page);
  const paperHash = await page.evaluate(() => location.hash);
  await page.click('button[data-preset="case2"]');
  await waitDone(page);
  assert.notEqual(await digest(page), paper);
  // Typing replaces the entry: Back skips the seed typed after the preset.
  await setControl(page, 'seed', 5);
  await page.goBack();
  await waitDone(page);
  assert.equal(await page.getAttribute('button[data-preset="paper"]', 'aria-pressed'), 'true');
  assert.equal(await page.evaluate(() => location.hash), paperHash);
  assert.equal(await digest(page), paper, 'Back shows the paper run again');
  assert.equal(await page.inputValue('[data-path="seed"]'), '1');
  // Only the hash changes (no reload): its scenario runs.
  await page.evaluate(() => { location.hash = '#s=' + encodeURIComponent(JSON.stringify({ horizon: 7 })); });
  await waitDone(page);
  assert.match(await page.textContent('#clock'), /\/ 7 s$/);
  assert.equal(await page.inputValue('[data-path="horizon"]'), '7');
  // A bad hash keeps the run and says why.
  await page.evaluate(() => { location.hash = '#s=' + encodeURIComponent('{"horizon":-3}'); });
  await page.waitForFunction(() => /`horizon`/.test(document.getElementById('messages').textContent));
  assert.match(await page.textContent('#clock'), /\/ 7 s$/);
  assert.deepEqual(problems, []);
  await page.close();
});

test('Refine: the batch fit of a finished run in a worker, equal to cloe run --refine --json; a new run forgets it', async () => {
  const { page, problems } = await open(`${origin}${BASE}?preset=robust#s=${encodeURIComponent(JSON.stringify({ horizon: 6 }))}`);
  assert.equal(await page.isDisabled('#refine-run'), false);
  assert.match(await page.textContent('#refine-status'), /Refines Cases 1, 2, 3 by a batch fit/);
  await page.click('#refine-run');
  await page.waitForFunction(() => document.body.dataset.refine === 'done', null, { timeout: 60000 });
  const got = await page.evaluate(() => globalThis.cloeTest.refine());
  const cli = cliRun(await hashOf(page), ['--refine']);
  assert.deepEqual(got.results.map((r) => r.case), [1, 2, 3]);
  for (const { case: n, refined } of got.results) {
    const want = cli.cases.find((c) => c.case === n).refined;
    // The same bits: JSON numbers round-trip f64 exactly.
    assert.deepEqual(refined.theta_hat, want.theta_hat, `case ${n} θ̂`);
    assert.deepEqual(refined.sd, want.sd, `case ${n} σ`);
    assert.deepEqual(refined.rms_error_vs_truth, want.rms_error_vs_truth, `case ${n} smoothed RMS`);
    assert.deepEqual(refined.diagnostics, want.diagnostics, `case ${n} the refined model's verdict`);
    assert.equal(refined.start_case, want.start_case);
  }
  const text = await page.textContent('#refine-table');
  assert.match(text, /Case 1 refined: \d+ trial steps?, converged/);
  assert.match(text, /Case 3 refined: .*one fit with Case 2/);
  assert.match(text, /smoothed \(refined model\)/);
  assert.match(text, /Refined model: [●○] (model adequate|output error)/);
  assert.doesNotMatch(text, /NaN/);
  assert.ok(Number(await page.getAttribute('#refine-table', 'data-ms')) > 0);
  console.log(`# refine of robust's 3 cases × 6 s in the page's worker: ${Number(await page.getAttribute('#refine-table', 'data-ms')).toFixed(0)} ms`);
  // A new run (the seed) forgets the refine; the paper's laws have nothing to refine.
  await setControl(page, 'seed', 5);
  assert.equal(await page.evaluate(() => document.body.dataset.refine), 'none');
  assert.equal(await page.textContent('#refine-table'), '');
  await page.goto(`${origin}${BASE}?preset=paper#s=${encodeURIComponent(JSON.stringify({ horizon: 2 }))}`);
  await waitDone(page);
  assert.equal(await page.isDisabled('#refine-run'), true);
  assert.match(await page.textContent('#refine-status'), /No case of this scenario runs a Gauss–Newton law/);
  assert.deepEqual(problems, []);
  await page.close();
});
