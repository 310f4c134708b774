// The hostable site (scripts/build-site.sh → site/): served under a sub-path as static
// hosting of a repository's pages does, the playground at the root runs a preset to the end
// and the book under docs/ loads, with every request answered, none leaving the origin, and
// nothing test-only shipped. Needs a built site: bash scripts/build-site.sh.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { root, startServer, launchBrowser } from './harness.mjs';

const site = path.join(root, 'site');
const BASE = '/cloe-drone/';

let server;
let origin;
let browser;

before(async () => {
  assert.ok(fs.existsSync(path.join(site, 'index.html')), 'site/ is missing: run bash scripts/build-site.sh');
  let port;
  ({ server, port } = await startServer(['--root', site, '--base', BASE]));
  origin = `http://127.0.0.1:${port}`;
  browser = await launchBrowser();
});

after(async () => {
  await browser?.close();
  server?.kill();
});

/** Opens `url`; returns the page and the problems seen: errors, failed or foreign requests. */
async function open(url) {
  const page = await browser.newPage({ viewport: { width: 1400, height: 900 } });
  const problems = [];
  page.on('pageerror', (e) => problems.push(`page error: ${e.message}`));
  page.on('console', (m) => { if (m.type() === 'error') problems.push(`console error: ${m.text()}`); });
  page.on('request', (r) => {
    const u = r.url();
    if (!u.startsWith(origin) && !u.startsWith('data:') && !u.startsWith('blob:')) problems.push(`foreign request: ${u}`);
  });
  page.on('requestfailed', (r) => problems.push(`failed request: ${r.url()}`));
  page.on('response', (r) => { if (r.status() >= 400) problems.push(`HTTP ${r.status()}: ${r.url()}`); });
  await page.goto(url);
  return { page, problems };
}

test('the site ships no test-only file', () => {
  assert.ok(!fs.existsSync(path.join(site, 'test-hook.js')), 'site/test-hook.js is test-only');
  for (const f of ['index.html', 'main.js', 'pkg/cloe_drone.js', 'pkg/cloe_drone_bg.wasm', 'docs/index.html']) {
    assert.ok(fs.existsSync(path.join(site, f)), `site/${f} missing`);
  }
});

test('under a sub-path the playground runs a preset to the end', async () => {
  const { page, problems } = await open(`${origin}${BASE}?preset=case1`);
  await page.waitForSelector('body[data-state="done"]', { timeout: 180000 });
  const rows = await page.locator('table tr').count();
  assert.ok(rows > 5, `the tables show the run (${rows} rows)`);
  // The page's links to the documentation land in the book.
  const intoBook = await page.$$eval('a[href]', (as) => [...new Set(as.map((a) => a.href).filter((h) => h.includes('/docs/')))]);
  assert.ok(intoBook.length >= 2, `the page links the book: ${intoBook.join(', ')}`);
  for (const href of intoBook) {
    assert.ok(href.startsWith(`${origin}${BASE}docs/`), `${href} stays under the sub-path`);
    assert.equal((await page.request.get(href)).status(), 200, href);
  }
  assert.deepEqual(problems, []);
  await page.close();
});

test('under a sub-path the book loads, and its links to the playground resolve', async () => {
  const { page, problems } = await open(`${origin}${BASE}docs/`);
  await page.waitForLoadState('load');
  const title = await page.title();
  assert.match(title, /cloe-drone/);
  // Every chapter of the table of contents loads from the sub-path.
  const chapters = await page.$$eval('nav#mdbook-sidebar a[href], .sidebar a[href], mdbook-sidebar-scrollbox a[href]',
    (as) => [...new Set(as.map((a) => a.href).filter((h) => h.endsWith('.html')))]);
  // Every chapter of docs/src/SUMMARY.md is in the table of contents.
  const summary = fs.readFileSync(path.join(root, 'docs', 'src', 'SUMMARY.md'), 'utf8');
  const listed = [...summary.matchAll(/\]\(([^)]+)\.md\)/g)].length;
  assert.ok(chapters.length >= listed, `the table of contents links ${chapters.length} chapters, SUMMARY.md lists ${listed}`);
  const intoPlayground = new Set();
  for (const href of chapters) {
    assert.ok(href.startsWith(`${origin}${BASE}docs/`), `chapter link ${href} stays under the sub-path`);
    const r = await page.request.get(href);
    assert.equal(r.status(), 200, href);
    for (const m of (await r.text()).matchAll(/(?:href|src)="([^"#]*)"/g)) {
      const u = new URL(m[1].replaceAll('&amp;', '&'), href);
      if (u.origin === origin && !u.pathname.startsWith(`${BASE}docs/`)) intoPlayground.add(u.href);
    }
  }
  // Links from the book into the playground (../?preset=…) land on the playground's page.
  assert.ok(intoPlayground.size > 0, 'the book links into the playground');
  for (const href of intoPlayground) {
    assert.ok(href.startsWith(`${origin}${BASE}`), `${href} stays under the sub-path`);
    const r = await page.request.get(href);
    assert.equal(r.status(), 200, href);
  }
  assert.deepEqual(problems, []);
  await page.close();
});

test("the book's chapters draw their live embeds of the playground", async () => {
  const docs = path.join(site, 'docs');
  // print.html, mdBook's whole book on one page, repeats the chapters' embeds.
  const chapters = fs.readdirSync(docs).filter((f) => f.endsWith('.html') && f !== 'print.html'
    && /<iframe src="\.\.\/\?embed=1/.test(fs.readFileSync(path.join(docs, f), 'utf8')));
  assert.ok(chapters.length >= 5, `chapters with a live embed: ${chapters.join(', ')}`);
  for (const chapter of chapters) {
    const started = Date.now();
    const { page, problems } = await open(`${origin}${BASE}docs/${chapter}`);
    const frames = page.locator('iframe[src^="../?embed=1"]');
    const n = await frames.count();
    for (let i = 0; i < n; i++) {
      const frame = frames.nth(i);
      await frame.scrollIntoViewIfNeeded();
      const inner = await (await frame.elementHandle()).contentFrame();
      await inner.waitForSelector('body[data-state="done"]', { timeout: 180000 });
    }
    console.log(`${chapter}: ${n} embed(s) drawn in ${((Date.now() - started) / 1000).toFixed(1)} s`);
    if (chapter === 'case1.html') await page.screenshot({ path: path.join(root, 'target', 'e2e', 'book-case1.png'), fullPage: false });
    assert.deepEqual(problems, [], chapter);
    await page.close();
  }
});
