// Unit tests of www/extras.js (the controls of plant.events, forecast and alarm) against the
// core in Node: the page's defaults of the fields the normalized scenario omits are the core's,
// and the horizon list parser; and the core's forecast paths (the ghost curves' data) as the
// page reads them. Needs www/pkg (scripts/build-web.sh).
import { test } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { DEFAULTS, parseList, FACTORS, newSwitch, SWITCH_HOVER } from '../../www/extras.js';

const root = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..', '..');
const pkg = await import(path.join(root, 'www/pkg/cloe_drone.js'));
pkg.initSync({ module: fs.readFileSync(path.join(root, 'www/pkg/cloe_drone_bg.wasm')) });

test('the page’s defaults of forecast and alarm are the core’s (the normalized scenario omits them)', () => {
  for (const key of Object.keys(DEFAULTS)) {
    const s = pkg.normalizeScenario({ [key]: structuredClone(DEFAULTS[key]) });
    assert.equal(key in s, false, `${key}: the page's default differs from the core's: ${JSON.stringify(s[key])}`);
    // A change of any one field is not the default any more (so the check above can fail).
    const changed = structuredClone(DEFAULTS[key]);
    changed.enabled = true;
    changed.start = 1;
    assert.equal(key in pkg.normalizeScenario({ horizon: 10, [key]: changed }), true);
  }
});

test('every factor of an event is a field of the core’s Scale', () => {
  for (const [k] of FACTORS) {
    const s = pkg.normalizeScenario({ plant: { theta: pkg.defaultScenario().plant.theta, events: [{ at: 10, scale: { [k]: 0.9 } }] } });
    assert.deepEqual(s.plant.events[0].scale, { [k]: 0.9 });
  }
  assert.throws(() => pkg.normalizeScenario({ plant: { theta: pkg.defaultScenario().plant.theta, events: [{ at: 10, scale: { mass: -1 } }] } }),
    (e) => e.field === 'plant.events[0].scale.mass' && /must be/.test(e.message));
});

test('newSwitch: the intent preset’s switch at the default horizon, inside any horizon; the core names reference.switch.at beyond it', () => {
  const intent = pkg.preset('intent');
  assert.deepEqual(newSwitch(intent.horizon), intent.reference.switch);
  assert.deepEqual(SWITCH_HOVER, [-2, 0, 2]);
  for (const horizon of [0.5, 7, 12, 33.3, 250]) {
    const sw = newSwitch(horizon);
    assert.ok(sw.at >= 0 && sw.at <= horizon, `${horizon}: ${sw.at}`);
    // Valid as it is, and the core keeps it unchanged.
    assert.deepEqual(pkg.normalizeScenario({ horizon, reference: { switch: sw } }).reference.switch, sw);
  }
  // Not a shared array: editing one switch's hover leaves the next one alone.
  newSwitch(10).position.hover[0] = 5;
  assert.deepEqual(newSwitch(10).position.hover, [-2, 0, 2]);
  // Off = absent; a switch time beyond the horizon and a bad hover are errors naming the field.
  assert.equal('switch' in pkg.normalizeScenario({ horizon: 10 }).reference, false);
  assert.throws(() => pkg.normalizeScenario({ horizon: 10, reference: { switch: { at: 11, position: { hover: [0, 0, 1] } } } }),
    (e) => e.field === 'reference.switch.at' && /0 ≤ at ≤ horizon/.test(e.message));
  assert.throws(() => pkg.normalizeScenario({ horizon: 10, reference: { switch: { at: 5, position: { hover: [0, 0, 1e5] } } } }),
    (e) => e.field === 'reference.switch.position.hover[2]');
  assert.equal(pkg.normalizeScenario({ horizon: 10, reference: { switch: { at: 5, position: 'paper' } } }).reference.switch.position, 'paper');
});

test('parseList reads a comma list and names a bad item', () => {
  assert.deepEqual(parseList('1, 2, 5'), { values: [1, 2, 5] });
  assert.deepEqual(parseList(' 0.5 ,3'), { values: [0.5, 3] });
  assert.deepEqual(parseList('1 2;4'), { values: [1, 2, 4] });
  assert.match(parseList('1, x, 3').error, /item 2, “x”, is not a finite number/);
  assert.match(parseList('1, 1e999').error, /item 2/);
  assert.match(parseList('  ').error, /at least one number/);
});

test('Playground.forecastPaths: [n, m, issue times, x y z …], each path from the case’s inferred position', () => {
  const pg = new pkg.Playground({ horizon: 10, record_every: 20, forecast: { enabled: true, every: 2, horizons: [0.5, 3], start: 2 } });
  pg.runToEnd();
  const t = pg.t(0);
  const cases = Array.from(pg.caseNumbers());
  assert.equal(cases.length, 3);
  cases.forEach((_, c) => {
    const fp = pg.forecastPaths(c);
    const [n, m] = fp;
    // Issued at 2, 4, 6, 8 s; 3 s = 150 samples of 20 steps ahead, plus the start.
    assert.deepEqual([n, m], [4, 151]);
    assert.deepEqual(Array.from(fp.slice(2, 2 + n)), [2, 4, 6, 8]);
    assert.equal(fp.length, 2 + n + 3 * n * m);
    for (let i = 0; i < n; i++) {
      const r = t.findIndex((x) => Math.abs(x - fp[2 + i]) < 1e-9);
      const at = 2 + n + 3 * m * i;
      for (let k = 0; k < 3; k++) assert.equal(fp[at + k], pg.output(c, k, r)[0], `case ${c} path ${i} coordinate ${k}`);
      for (let j = 0; j < 3 * m; j++) assert.ok(Number.isFinite(fp[at + j]));
    }
  });
  assert.deepEqual(Array.from(new pkg.Playground({ horizon: 1 }).forecastPaths(0)), [0, 0]);
  assert.throws(() => pg.forecastPaths(3), (e) => e.field === 'case');
});

test('forecastAt picks the latest path issued at or before the playhead', async () => {
  const { forecastAt } = await import('../../www/state.js');
  // Two paths of two points: issued at 1 s and 3 s.
  const fp = [2, 2, 1, 3, 10, 11, 12, 13, 14, 15, 20, 21, 22, 23, 24, 25];
  assert.equal(forecastAt(fp, 0.5), null);
  assert.deepEqual(forecastAt(fp, 1), { t: 1, xs: [10, 13], ys: [11, 14], zs: [12, 15] });
  assert.deepEqual(forecastAt(fp, 2.9).t, 1);
  assert.deepEqual(forecastAt(fp, 100), { t: 3, xs: [20, 23], ys: [21, 24], zs: [22, 25] });
  assert.equal(forecastAt([0, 0], 5), null);
  assert.equal(forecastAt(null, 5), null);
  // The core's own layout: the path issued at 4 s of a real run is the one shown at 4.5 s.
  const pg = new pkg.Playground({ horizon: 6, forecast: { enabled: true, every: 1, horizons: [1], start: 2 } });
  pg.runToEnd();
  assert.equal(forecastAt(pg.forecastPaths(0), 4.5).t, 4);
  assert.equal(forecastAt(pg.forecastPaths(0), 4.5).xs[0], pg.output(0, 0, pg.t(0).findIndex((x) => Math.abs(x - 4) < 1e-9))[0]);
});
