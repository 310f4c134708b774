// Unit tests of www/extras.js (the controls of plant.events, forecast and alarm) against the
// core in Node: the page's defaults of the fields the normalized scenario omits are the core's,
// and the horizon list parser. Needs www/pkg (scripts/build-web.sh).
import { test } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { DEFAULTS, parseList, FACTORS } from '../../www/extras.js';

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

test('parseList reads a comma list and names a bad item', () => {
  assert.deepEqual(parseList('1, 2, 5'), { values: [1, 2, 5] });
  assert.deepEqual(parseList(' 0.5 ,3'), { values: [0.5, 3] });
  assert.deepEqual(parseList('1 2;4'), { values: [1, 2, 4] });
  assert.match(parseList('1, x, 3').error, /item 2, “x”, is not a finite number/);
  assert.match(parseList('1, 1e999').error, /item 2/);
  assert.match(parseList('  ').error, /at least one number/);
});
