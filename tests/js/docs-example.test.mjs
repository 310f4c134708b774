// The WebAssembly API chapter's example (docs/src/wasm-api.md, its first ```js block) runs
// as printed against the built package, and prints what its comments say. Two lines are
// adapted for Node: the import names the package's file, and init() is given the wasm's
// bytes (Node's fetch cannot read a file: URL). Needs a built package: bash scripts/build-web.sh.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';

const root = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..', '..');

test("the WebAssembly API chapter's example runs and prints what it says", async () => {
  const chapter = fs.readFileSync(path.join(root, 'docs/src/wasm-api.md'), 'utf8');
  const block = /```js\n([\s\S]*?)```/.exec(chapter);
  assert.ok(block, 'docs/src/wasm-api.md has a ```js example');
  let code = block[1];
  assert.ok(code.includes("from './pkg/cloe_drone.js'") && code.includes('await init();'), 'the example imports the package and calls init()');
  const pkg = pathToFileURL(path.join(root, 'www/pkg/cloe_drone.js')).href;
  const wasm = path.join(root, 'www/pkg/cloe_drone_bg.wasm');
  code = code.replace("from './pkg/cloe_drone.js'", `from ${JSON.stringify(pkg)}`)
    .replace('await init();', `await init({ module_or_path: (await import('node:fs')).readFileSync(${JSON.stringify(wasm)}) });`);
  assert.ok(code.split('\n').length <= 30, 'the example is short');
  const file = path.join(fs.mkdtempSync(path.join(os.tmpdir(), 'cloe-docs-')), 'example.mjs');
  fs.writeFileSync(file, code);
  const printed = [];
  const log = console.log;
  console.log = (...a) => printed.push(a);
  try {
    await import(pathToFileURL(file).href);
  } finally {
    console.log = log;
  }
  const { caseInfo } = await import(pkg);
  assert.equal(printed.length, 5, 'five console.log lines');
  assert.deepEqual(printed[0][0], caseInfo().map((c) => c.label), 'every registered case');
  const report = printed[1][0];
  assert.equal(report.horizon, 20, 'the report of the 20 s run');
  assert.ok(report.done, 'run to its end');
  assert.deepEqual(report.cases.map((c) => c.case), [1, 2, 3], "the paper's three cases");
  for (const c of report.cases) {
    for (const k of ['theta_err_pct', 'mean_abs_error', 'rms_error_vs_truth', 'noise_attenuation']) {
      assert.ok(c[k].length > 0 && c[k].every(Number.isFinite), `case ${c.case}: ${k}`);
    }
  }
  assert.deepEqual({ ...printed[2][0], cases: [...printed[2][0].cases] }, { drone: false, cases: [2] }, 'one case re-run');
  assert.deepEqual(printed[3].slice(0, 2), ['dt', 'out_of_range'], 'the error names the field and its kind');
  assert.match(String(printed[3][2]), /dt/);
  assert.deepEqual([...printed[4][0].seeds], [1, 2, 3], 'the sweep statistics over the three seeds');
});
