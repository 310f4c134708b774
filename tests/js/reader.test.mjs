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
