// Unit tests of the JSON editor's pure helpers (www/jsonedit.js), in Node.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { formatJson, applyEdits } from '../../www/jsonedit.js';

test('formatJson round-trips and puts arrays of numbers on one line', () => {
  const v = { seed: 1, cases: { physics: { enabled: true, gamma: [20, 20, 2000, 2000, 2000, 20, 20, 20, 1] } }, excitation: { force: [{ amplitude: 1, frequency: 2, phase: 0 }] }, e: [], o: {} };
  const text = formatJson(v);
  assert.deepEqual(JSON.parse(text), v);
  assert.match(text, /"gamma": \[20, 20, 2000, 2000, 2000, 20, 20, 20, 1\]/);
  assert.ok(text.split('\n').length <= 16, text);
  assert.match(text, /"o": \{\}/);
});

test('applyEdits applies only what the editor changed onto the current scenario', () => {
  const base = { seed: 1, horizon: 100, cases: { a: { g: [1, 2], on: true }, b: { on: true } } };
  const current = { seed: 7, horizon: 100, cases: { a: { g: [1, 2], on: false }, b: { on: true } } };
  const edited = { seed: 1, horizon: 20, cases: { a: { g: [1, 5], on: true }, b: { on: true } } };
  assert.deepEqual(applyEdits(base, edited, current), { seed: 7, horizon: 20, cases: { a: { g: [1, 5], on: false }, b: { on: true } } });
  // Nothing edited: the current scenario, unchanged (and not the same object).
  const same = applyEdits(base, structuredClone(base), current);
  assert.deepEqual(same, current);
  assert.notEqual(same, current);
  // A field added or removed in the editor is added or removed.
  const { horizon, ...noHorizon } = base;
  assert.equal('horizon' in applyEdits(base, { ...noHorizon, x: 1 }, current), false);
  assert.equal(applyEdits(base, { ...base, x: 1 }, current).x, 1);
  // Another variant (a one-key object with another key) replaces the field whole.
  assert.deepEqual(applyEdits({ y: { constant: 0 }, s: 1 }, { y: { sine: { a: 1 } }, s: 1 }, { y: { constant: 0.5 }, s: 2 }), { y: { sine: { a: 1 } }, s: 2 });
});
