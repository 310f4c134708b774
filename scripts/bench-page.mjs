// The page's timings and memory in headless Chromium, for one or more builds of the site
// alternated round by round in the same browser (so that a loaded machine slows them alike):
// per preset the time to its first full result (`data-wall-ms` of #timing), its ratio to the
// `paper` preset's of the same round, a one-case control change and a full re-run on the
// default page, and the memory each page holds once done: the renderer's proportional set
// size (PSS, /proc, Linux) added by the page, and the WebAssembly memories of the page and
// its workers (the test hook's `memory()`, only where the build has it).
//   node scripts/bench-page.mjs [--rounds N] [--site NAME=DIR ...] [--presets a,b,c]
// Without --site: the site in www/ (built by scripts/build-web.sh). Prints medians per site.
import path from 'node:path';
import { root, startServer, launchBrowser, rendererMemory } from '../tests/js/harness.mjs';

const args = process.argv.slice(2);
const opt = (name, def) => {
  const i = args.indexOf(name);
  return i >= 0 ? args[i + 1] : def;
};
const rounds = Number(opt('--rounds', 5));
const presets = opt('--presets', 'paper,robust,compare-robust').split(',');
const sites = args.flatMap((a, i) => (a === '--site' ? [args[i + 1]] : [])).map((s) => {
  const [name, dir] = s.split('=');
  return { name, dir: path.resolve(dir) };
});
if (!sites.length) sites.push({ name: 'www', dir: path.join(root, 'www') });

const median = (xs) => {
  const s = [...xs].sort((a, b) => a - b);
  const m = Math.floor(s.length / 2);
  return s.length % 2 ? s[m] : (s[m - 1] + s[m]) / 2;
};

const waitDone = async (page) => {
  await page.waitForTimeout(50);
  await page.waitForFunction(() => document.body.dataset.state === 'done' && !document.querySelector('#progress.busy'), null, { timeout: 120000 });
};

/** Loads `url` in a fresh context; returns its wall time, memory and the page (still open). */
async function load(browser, cdp, url) {
  const context = await browser.newContext({ viewport: { width: 1400, height: 900 } });
  const mem0 = await rendererMemory(cdp);
  const page = await context.newPage();
  await page.addInitScript(() => {
    if (location.pathname.startsWith('/s/')) import(new URL('test-hook.js', location.href).href);
  });
  await page.goto(url);
  await waitDone(page);
  const wall = Number(await page.getAttribute('#timing', 'data-wall-ms'));
  await page.waitForTimeout(300);
  const pss = (await rendererMemory(cdp)) - mem0;
  const wasm = await page.evaluate(() => globalThis.cloeTest?.memory?.() ?? null);
  return { context, page, wall, pss, wasm: wasm ? await wasm : null };
}

/** A control change on `page`: sets `field` to `value` and returns the wall time (ms). */
async function change(page, field, value) {
  const sel = `[data-path="${field}"]`;
  await page.evaluate((s) => document.querySelector(s).closest('details')?.setAttribute('open', ''), sel);
  await page.fill(sel, String(value));
  await page.press(sel, 'Enter');
  await waitDone(page);
  return Number(await page.getAttribute('#timing', 'data-wall-ms'));
}

const browser = await launchBrowser();
const cdp = await browser.newBrowserCDPSession();
const servers = [];
for (const s of sites) {
  const { server, port } = await startServer(['--root', s.dir, '--base', '/s/']);
  servers.push(server);
  s.origin = `http://127.0.0.1:${port}/s/`;
  s.r = Object.fromEntries(presets.map((p) => [p, []]));
  Object.assign(s.r, { ratio: Object.fromEntries(presets.map((p) => [p, []])), one: [], full: [], pss: {}, wasm: {} });
}
try {
  for (let round = 0; round < rounds; round++) {
    const order = round % 2 ? [...sites].reverse() : sites;
    for (const s of order) {
      const walls = {};
      for (const p of presets) {
        const r = await load(browser, cdp, `${s.origin}?preset=${p}`);
        walls[p] = r.wall;
        s.r[p].push(r.wall);
        (s.r.pss[p] ??= []).push(r.pss);
        if (r.wasm) (s.r.wasm[p] ??= []).push(r.wasm);
        if (p === 'paper') {
          // The default page: a one-case change (Case 2 Γ1) and a full re-run (the seed).
          const f = 'cases.admittance.gamma[0]';
          const g = Number(await r.page.inputValue(`[data-path="${f}"]`));
          s.r.one.push(await change(r.page, f, g * 2));
          s.r.full.push(await change(r.page, 'seed', 20 + round));
        }
        await r.context.close();
      }
      for (const p of presets) s.r.ratio[p].push(walls[p] / walls.paper);
      console.log(`round ${round + 1} ${s.name}: ${presets.map((p) => `${p} ${walls[p].toFixed(0)} ms`).join(', ')}; one-case ${s.r.one.at(-1).toFixed(0)} ms, full ${s.r.full.at(-1).toFixed(0)} ms`);
    }
  }
} finally {
  await browser.close();
  for (const s of servers) s.kill();
}
for (const s of sites) {
  console.log(`\n${s.name} (${s.dir}), medians of ${rounds}:`);
  for (const p of presets) {
    const w = s.r.wasm[p]?.length ? `, wasm memories ${median(s.r.wasm[p].map((m) => m.total / 1048576)).toFixed(0)} MB (${s.r.wasm[p].at(-1).parts.map((b) => (b / 1048576).toFixed(0)).join(' + ')})` : '';
    console.log(`  ${p}: ${median(s.r[p]).toFixed(0)} ms, × paper ${median(s.r.ratio[p]).toFixed(2)}; renderer PSS +${median(s.r.pss[p]).toFixed(0)} MB${w}`);
  }
  const ratios = s.r.one.map((o, i) => o / s.r.full[i]);
  console.log(`  one-case change ${median(s.r.one).toFixed(0)} ms, full re-run ${median(s.r.full).toFixed(0)} ms, ratio ${median(ratios).toFixed(2)}`);
}
