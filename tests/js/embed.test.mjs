// End-to-end test of embeds in Debian's headless Chromium, driven by playwright-core. Serves
// the built site (www/) under a sub-path and checks:
//   - the embed layout: at 640×480, 735×480 (the book's frames), 800×600 and 1024×768, for
//     every `plots` value, two chart panels,
//     a pair with tables and three panels (each tab), no scrollbars and nothing clipped
//     (panels, titles, tick labels, the key, the play bar inside the frame);
//   - a docs-like page with four embeds, two below the fold, same-site and cross-site
//     (127.0.0.1 against localhost): the visible ones reach `done`; the ones below stay
//     `waiting` with no WebAssembly request until scrolled into view, then reach `done`; no
//     long task over 100 ms in the parent page (PerformanceObserver 'longtask'), the embeds
//     followed through the states they post to the parent;
//   - an embed that plays pauses while scrolled far from view and resumes when back.
// It prints, never asserts, the figures: time to the two visible embeds drawn against one
// embed alone, and the renderers' memory per embed (PSS from /proc, Linux).
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import os from 'node:os';
import { root, startServer, launchBrowser, rendererMemory } from './harness.mjs';

const shots = path.join(root, 'target', 'e2e');
fs.mkdirSync(shots, { recursive: true });
const BASE = '/cloe-drone/';
const PLOTS = ['path', 'states', 'theta', 'errors', 'forecast', 'sweep', 'family', 'tables'];
/** A short flight with forecasts (the forecast panel draws, the tables have all their parts). */
const SCENARIO = { horizon: 20, forecast: { enabled: true, every: 1, horizons: [1, 2, 5], start: 4 } };
const HASH = '#s=' + encodeURIComponent(JSON.stringify(SCENARIO));

let server;
let port;
let browser;

/**
 * The served tree: the site under /cloe-drone/ (a link to www/) and the docs pages under
 * /docs/ (written by `docsRun`), so that a docs page and its embeds can share an origin.
 */
const tree = fs.mkdtempSync(path.join(os.tmpdir(), 'cloe-embed-'));
fs.symlinkSync(path.join(root, 'www'), path.join(tree, 'cloe-drone'));
fs.mkdirSync(path.join(tree, 'docs'));

before(async () => {
  ({ server, port } = await startServer(['--root', tree, '--base', '/']));
  browser = await launchBrowser();
});

after(async () => {
  await browser?.close();
  server?.kill();
  fs.rmSync(tree, { recursive: true, force: true });
});

const site = (host = '127.0.0.1') => `http://${host}:${port}${BASE}`;

/** Loads the test hook (www/test-hook.js, which the page itself never loads) in the playground's frames. */
function testHook(base) {
  globalThis.cloeTest = { cspViolations: [] };
  if (location.pathname.startsWith(base)) import(new URL('test-hook.js', location.href).href);
}

/** A fresh page; collects console errors, page errors and requests leaving the two hosts. */
async function newPage(viewport) {
  const page = await browser.newPage({ viewport });
  await page.addInitScript(testHook, BASE);
  const problems = [];
  page.on('console', (m) => { if (m.type() === 'error' || m.type() === 'warning') problems.push(`console ${m.type()}: ${m.text()}`); });
  page.on('pageerror', (e) => problems.push(`page error: ${e.message}`));
  page.on('request', (r) => { if (!/^http:\/\/(127\.0\.0\.1|localhost):\d+\//.test(r.url()) && !/^(data|blob):/.test(r.url())) problems.push(`foreign request: ${r.url()}`); });
  return { page, problems };
}

const waitState = (frame, value, timeout = 60000) => frame.waitForFunction((v) => document.body.dataset.state === v, value, { timeout });

/**
 * In the embed on display: whatever overflows the frame or is clipped. Every visible element
 * of the play bar, the tabs, the key and the panels lies inside the frame; no text overflows
 * its box; every chart's y axis is wider than its longest tick label.
 */
function clipped() {
  const W = document.documentElement.clientWidth;
  const H = window.innerHeight;
  const out = [];
  const doc = document.documentElement;
  if (doc.scrollHeight > H + 1 || doc.scrollWidth > W + 1) out.push(`page ${doc.scrollWidth}×${doc.scrollHeight} in ${W}×${H}`);
  const name = (e) => `${e.tagName.toLowerCase()}${e.id ? '#' + e.id : ''}.${e.className}:${(e.textContent || '').trim().slice(0, 30)}`;
  const roots = ['#transport', '#embed-tabs', '#key', '#messages', ...[...document.querySelectorAll('[data-plot]')].filter((p) => !p.hidden).map((p) => `#${p.id}`)];
  for (const sel of roots) {
    const r = document.querySelector(sel);
    if (!r || r.offsetParent === null) continue;
    for (const e of [r, ...r.querySelectorAll('*')]) {
      if (e.offsetParent === null && getComputedStyle(e).position !== 'fixed') continue;
      const b = e.getBoundingClientRect();
      if (b.width === 0 || b.height === 0) continue;
      if (b.left < -1 || b.top < -1 || b.right > W + 1 || b.bottom > H + 1) out.push(`${name(e)} at ${b.left.toFixed(0)},${b.top.toFixed(0)}–${b.right.toFixed(0)},${b.bottom.toFixed(0)}`);
      const text = [...e.childNodes].some((n) => n.nodeType === 3 && n.textContent.trim());
      if (text && getComputedStyle(e).display !== 'inline' && (e.scrollWidth > e.clientWidth + 1 || e.scrollHeight > e.clientHeight + 2)) out.push(`text overflows ${name(e)}: ${e.scrollWidth}×${e.scrollHeight} in ${e.clientWidth}×${e.clientHeight}`);
    }
  }
  for (const c of globalThis.cloeTest.clippedTicks()) out.push(c);
  return out;
}

/** Opens an embed at `viewport` and waits for its run; returns the page. */
async function openEmbed(query, viewport) {
  const { page, problems } = await newPage(viewport);
  await page.goto(`${site()}?embed=1&${query}${HASH}`);
  await waitState(page, 'done');
  await page.waitForTimeout(100);
  return { page, problems };
}

test('embed layout: no scrollbars and nothing clipped at 640×480, 735×480, 800×600 and 1024×768, for every panel and layout', async () => {
  const layouts = [...PLOTS.map((p) => [p]), ['path', 'theta'], ['states', 'errors'], ['theta', 'tables'], ['path', 'theta', 'tables']];
  // 735×480: a frame of width 100% and height 480 in the book's text column.
  for (const viewport of [{ width: 640, height: 480 }, { width: 735, height: 480 }, { width: 800, height: 600 }, { width: 1024, height: 768 }]) {
    const { page, problems } = await newPage(viewport);
    for (const plots of layouts) {
      const label = `${viewport.width}×${viewport.height} plots=${plots.join(',')}`;
      await page.goto(`${site()}?embed=1&plots=${plots.join(',')}${HASH}`);
      await waitState(page, 'done');
      await page.waitForTimeout(150);
      const tabs = await page.$$eval('#embed-tabs button', (bs) => bs.map((b) => b.dataset.tab));
      for (const tab of tabs.length ? tabs : [null]) {
        if (tab) {
          await page.click(`#embed-tabs button[data-tab="${tab}"]`);
          await page.waitForTimeout(100);
        }
        const where = `${label}${tab ? ` tab ${tab}` : ''}`;
        assert.deepEqual(await page.evaluate(clipped), [], where);
        const panels = await page.$$eval('[data-plot]', (ps) => ps.filter((p) => !p.hidden).map((p) => p.dataset.plot));
        assert.deepEqual(panels, tab ? [tab] : plots, where);
        await page.screenshot({ path: path.join(shots, `embed-${viewport.width}x${viewport.height}-${plots.join('-')}${tab ? '-' + tab : ''}.png`) });
        if (panels.includes('tables')) await eachTable(page, where);
      }
    }
    // No play bar with controls=0.
    await page.goto(`${site()}?embed=1&plots=theta&controls=0${HASH}`);
    await waitState(page, 'done');
    assert.equal(await page.isVisible('#transport'), false);
    assert.deepEqual(await page.evaluate(clipped), [], 'controls=0');
    assert.deepEqual(problems, []);
    await page.close();
  }
});

/** Smallest text (px, after the panel's zoom) an embed's table may show: still legible. */
const LEGIBLE_PX = 8;

/**
 * The tables panel shows one table at a time: for each of its tabs, nothing is clipped and
 * the table's text, zoomed to fit, is at least LEGIBLE_PX.
 */
async function eachTable(page, where) {
  const names = await page.$$eval('#table-tabs button', (bs) => bs.map((b) => b.dataset.table));
  assert.ok(names.length >= 2 && names[0].startsWith('Table II'), `${where}: the tables' tabs ${names}`);
  for (const name of names) {
    await page.click(`#table-tabs button[data-table="${name}"]`);
    await page.waitForTimeout(50);
    assert.deepEqual(await page.evaluate(clipped), [], `${where} table ${name}`);
    const shown = await page.evaluate(() => {
      const visible = [...document.querySelectorAll('#tables > *')].filter((t) => !t.hidden);
      const zoom = Number(document.querySelector('[data-plot="tables"]').style.zoom || 1);
      return { count: visible.length, px: parseFloat(getComputedStyle(visible[0].querySelector('td, th')).fontSize) * zoom };
    });
    assert.equal(shown.count, 1, `${where}: one table at a time`);
    assert.ok(shown.px >= LEGIBLE_PX, `${where} table ${name}: text of ${shown.px.toFixed(1)} px`);
  }
  await page.click(`#table-tabs button[data-table="${names[0]}"]`);
}

test('embed parameters: tab, t, cases and autoplay start the embed as asked; a bad value names the parameter', async () => {
  const { page, problems } = await openEmbed('plots=path,theta,tables&tab=theta&t=5&cases=2', { width: 800, height: 600 });
  assert.deepEqual(await page.$$eval('[data-plot]', (ps) => ps.filter((p) => !p.hidden).map((p) => p.dataset.plot)), ['theta']);
  assert.equal(await page.textContent('#clock'), 't = 5.00 s / 20 s');
  assert.deepEqual(await page.$$eval('#key button[data-case]', (bs) => bs.map((b) => b.dataset.case)), ['2']);
  assert.equal(await page.textContent('#messages'), '');
  await page.click('#btn-end');
  assert.equal(await page.textContent('#clock'), 't = 20.00 s / 20 s');
  await page.close();
  const auto = await openEmbed('plots=theta&autoplay=1', { width: 800, height: 600 });
  await auto.page.waitForFunction(() => document.getElementById('btn-play').getAttribute('aria-pressed') === 'true');
  await auto.page.close();
  const bad = await openEmbed('plots=theta&tab=path&t=soon&cases=7', { width: 800, height: 600 });
  const msg = await bad.page.textContent('#messages');
  assert.match(msg, /Ignored cases=7: use a comma list of case numbers among 1, 2, 3, 4, 5/);
  assert.match(msg, /Ignored tab=path: use one of the panels shown \(theta\)/);
  assert.match(msg, /Ignored t=soon: use a time in seconds/);
  assert.equal(await bad.page.textContent('#clock'), 't = 20.00 s / 20 s');
  assert.deepEqual([...problems, ...auto.problems, ...bad.problems], []);
  await bad.page.close();
});

test('an embed that plays pauses while scrolled far from view and resumes when back', async () => {
  const { page, problems } = await newPage({ width: 1000, height: 700 });
  const file = 'autoplay.html';
  fs.writeFileSync(path.join(tree, 'docs', file), `<!doctype html><html><head><meta charset="utf-8"><link rel="icon" href="data:,"></head><body>
<iframe name="p" src="${BASE}?embed=1&plots=theta&autoplay=1&t=0${HASH}" width="640" height="480" style="border:0"></iframe><div style="height:5000px"></div></body></html>`);
  await page.goto(`http://127.0.0.1:${port}/docs/${file}`);
  let frame;
  while (!(frame = page.frame({ name: 'p' }))) await page.waitForTimeout(50);
  await waitState(frame, 'done');
  const playing = () => frame.evaluate(() => document.getElementById('btn-play').getAttribute('aria-pressed') === 'true');
  const clock = () => frame.evaluate(() => document.getElementById('clock').textContent);
  await frame.waitForFunction(() => document.getElementById('btn-play').getAttribute('aria-pressed') === 'true');
  await page.evaluate(() => window.scrollTo(0, document.body.scrollHeight));
  await frame.waitForFunction(() => document.getElementById('btn-play').getAttribute('aria-pressed') === 'false');
  const away = await clock();
  await page.waitForTimeout(600);
  assert.equal(await clock(), away, 'the playhead stays while the embed is far from view');
  await page.evaluate(() => window.scrollTo(0, 0));
  await frame.waitForFunction(() => document.getElementById('btn-play').getAttribute('aria-pressed') === 'true');
  await frame.waitForFunction((t) => document.getElementById('clock').textContent !== t, away);
  assert.ok(await playing(), 'playing again once back in view');
  assert.deepEqual(problems, []);
  await page.close();
});

/** A docs page: a paragraph, two embeds side by side, a long text, two more embeds. */
function docsPage(src) {
  const frame = (q, name) => `<iframe name="${name}" src="${src}?embed=1&${q}${HASH}" width="640" height="480" style="border:0" title="${name}"></iframe>`;
  return `<!doctype html><html><head><meta charset="utf-8"><title>docs</title><link rel="icon" href="data:,"></head><body style="margin:8px;font:16px sans-serif">
<h1>Embedding the playground</h1><p>Two embeds on the first screen.</p>
<div style="display:flex;gap:8px">${frame('plots=path,theta', 'a')}${frame('plots=states', 'b')}</div>
<div style="height:4000px"><p>A long text between the embeds.</p></div>
${frame('plots=errors', 'c')}${frame('plots=theta&cases=1', 'd')}
</body></html>`;
}

/**
 * In the parent page from its first moment: its long tasks, and each embed's states as the
 * embed posts them (lazy.js `tellParent`), by frame name. The test follows the embeds
 * through these messages only: a DevTools evaluation inside a same-site frame would run on
 * the parent's thread and count among its tasks.
 */
function watchParent() {
  if (window.top !== window) return;
  window.longTasks = [];
  new PerformanceObserver((l) => { for (const e of l.getEntries()) window.longTasks.push(Math.round(e.duration)); }).observe({ type: 'longtask', buffered: true });
  window.embedStates = {};
  window.addEventListener('message', (e) => {
    if (e.data?.type !== 'cloe-drone:state') return;
    const frame = [...document.querySelectorAll('iframe')].find((f) => f.contentWindow === e.source);
    if (frame) (window.embedStates[frame.name] ??= []).push(e.data.state);
  });
}

/** Waits until the embed in the frame named `name` of `page` has posted `state`. */
const waitPosted = (page, name, state, timeout = 60000) => page.waitForFunction(([n, v]) => window.embedStates[n]?.at(-1) === v, [name, state], { timeout });

/** Opens the docs page at `parentHost` with embeds from `embedHost`; returns its figures. */
async function docsRun(parentHost, embedHost, { alone = false } = {}) {
  const cdp = await browser.newBrowserCDPSession();
  const mem0 = await rendererMemory(cdp);
  const { page, problems } = await newPage({ width: 1400, height: 900 });
  await page.addInitScript(watchParent);
  // A page of its own origin (not an intercepted response): the browser lets a loopback page
  // frame another loopback origin.
  const file = `${alone ? 'alone' : 'embeds'}-${parentHost}-${embedHost}.html`;
  const url = `http://${parentHost}:${port}/docs/${file}`;
  const src = parentHost === embedHost ? BASE : site(embedHost);
  const body = alone ? `<!doctype html><html><head><meta charset="utf-8"><link rel="icon" href="data:,"></head><body><iframe name="a" src="${src}?embed=1&plots=path,theta${HASH}" width="640" height="480" style="border:0"></iframe></body></html>` : docsPage(src);
  fs.writeFileSync(path.join(tree, 'docs', file), body);
  const wasm = [];
  page.on('request', (r) => { if (r.url().endsWith('.wasm')) wasm.push(r.frame().name()); });
  const t0 = Date.now();
  await page.goto(url);
  await Promise.all((alone ? ['a'] : ['a', 'b']).map((n) => waitPosted(page, n, 'done')));
  const drawn = Date.now() - t0;
  const out = { page, problems, drawn, wasm, cdp };
  if (!alone) {
    await page.waitForTimeout(1500);
    out.below = await page.evaluate(() => ['c', 'd'].map((n) => window.embedStates[n]?.at(-1) ?? null));
    out.wasmBefore = wasm.slice();
    for (const n of ['c', 'd']) {
      await page.evaluate((nm) => document.querySelector(`iframe[name="${nm}"]`).scrollIntoView(), n);
      await waitPosted(page, n, 'done');
    }
    await page.waitForTimeout(300);
    out.cover = await page.screenshot({ path: path.join(shots, `embeds-docs-${parentHost === embedHost ? 'same' : 'cross'}-site.png`) });
    out.longTasks = await page.evaluate(() => window.longTasks);
    out.states = await page.evaluate(() => window.embedStates);
    out.memory = ((await rendererMemory(cdp)) - mem0) / 4;
  }
  return out;
}

for (const [label, parentHost, embedHost] of [['same-site', '127.0.0.1', '127.0.0.1'], ['cross-site', 'localhost', '127.0.0.1']]) {
  test(`four embeds on a docs page (${label}): the visible ones run, the ones below the fold wait without a wasm request until scrolled, no long task over 100 ms in the parent`, async () => {
    const one = await docsRun(parentHost, embedHost, { alone: true });
    await one.page.close();
    const run = await docsRun(parentHost, embedHost);
    assert.deepEqual(run.below, ['waiting', 'waiting'], 'the embeds below the fold wait');
    for (const n of ['a', 'b', 'c', 'd']) assert.deepEqual(run.states[n], ['waiting', 'running', 'done'], `the states embed ${n} posted`);
    assert.deepEqual(run.wasmBefore.sort(), ['a', 'b'], 'only the visible embeds fetched the core');
    assert.deepEqual(run.wasm.sort(), ['a', 'b', 'c', 'd'], 'each embed fetched the core once it ran');
    const worst = Math.max(0, ...run.longTasks);
    console.log(`# ${label}: two visible embeds drawn in ${run.drawn} ms, one embed alone ${one.drawn} ms (ratio ${(run.drawn / one.drawn).toFixed(2)}); `
      + `parent's long tasks: ${run.longTasks.length} (longest ${worst} ms); renderers' memory per embed: ${run.memory.toFixed(0)} MB (PSS)`);
    // No long task over 100 ms in the parent. A cross-site embed runs in a process of its
    // own; a same-site one shares the parent's thread, and its start, its reading of the
    // worker's reply and its drawing are cut into tasks (main.js, app.js, runner.js, views.js).
    assert.ok(worst <= 100, `a long task of ${worst} ms in the parent page (all: ${run.longTasks.join(', ')})`);
    assert.deepEqual([...one.problems, ...run.problems], []);
    await run.page.close();
  });
}
