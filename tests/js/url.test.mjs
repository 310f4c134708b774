// Unit tests of www/url.js (no browser, no wasm): hostile and malformed URLs are parsed into
// data and readable messages, never thrown, never passed on as anything but plain values.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { readUrl, encodeScenario, PLOTS, MAX_HASH } from '../../www/url.js';

const BASE = 'http://127.0.0.1:8080/cloe-drone/';
const withHash = (text) => `${BASE}#s=${encodeURIComponent(text)}`;

test('no fragment: defaults, no errors', () => {
  assert.deepEqual(readUrl(BASE), { scenario: null, errors: [], embed: false, plots: PLOTS });
});

test('a scenario round-trips through encodeScenario', () => {
  const s = { seed: 7, horizon: 30, cases: { admittance: { gamma: [1, 2, 3, 4, 5, 6, 7, 8, 9] } }, note: '#&=%?' };
  const r = readUrl(`${BASE}#${encodeScenario(s)}`);
  assert.deepEqual(r.scenario, s);
  assert.deepEqual(r.errors, []);
});

test('an oversize fragment is refused without parsing', () => {
  const big = withHash(JSON.stringify({ x: 'a'.repeat(MAX_HASH) }));
  const r = readUrl(big);
  assert.equal(r.scenario, null);
  assert.equal(r.errors.length, 1);
  assert.match(r.errors[0], /characters long \(at most 40000\); showing the defaults/);
});

test('a fragment that is not JSON', () => {
  for (const text of ['<script>alert(1)</script>', '{"seed":', 'NaN', "{'a':1}", '']) {
    const r = readUrl(withHash(text));
    assert.equal(r.scenario, null, text);
    assert.equal(r.errors.length, 1, text);
    assert.match(r.errors[0], /not valid JSON|not a JSON object/, text);
  }
});

test('JSON that is not an object: array, null, number, string', () => {
  for (const text of ['[1,2,3]', 'null', '42', '"a string"', 'true']) {
    const r = readUrl(withHash(text));
    assert.equal(r.scenario, null, text);
    assert.deepEqual(r.errors, ["The link's scenario is not a JSON object; showing the defaults."], text);
  }
});

test('a fragment without s=', () => {
  const r = readUrl(`${BASE}#x=1`);
  assert.equal(r.scenario, null);
  assert.match(r.errors[0], /no scenario \(expected #s=…\)/);
});

test('markup in keys stays data: the object is returned as parsed, for the core to reject', () => {
  const key = '<img src=x onerror=alert(1)>';
  const r = readUrl(withHash(JSON.stringify({ [key]: 1, seed: '<b>2</b>' })));
  assert.deepEqual(Object.keys(r.scenario), [key, 'seed']);
  assert.equal(r.scenario.seed, '<b>2</b>');
  assert.deepEqual(r.errors, []);
});

test('__proto__ in the JSON does not pollute prototypes', () => {
  const r = readUrl(withHash('{"__proto__":{"polluted":1},"seed":3}'));
  assert.equal(r.scenario.seed, 3);
  assert.equal({}.polluted, undefined);
  assert.equal(Object.prototype.hasOwnProperty.call(r.scenario, '__proto__'), true);
});

test('bad embed values are ignored with a message; good ones are read', () => {
  assert.equal(readUrl(`${BASE}?embed=1`).embed, true);
  assert.equal(readUrl(`${BASE}?embed=true`).embed, true);
  for (const v of ['0', 'false']) assert.deepEqual(readUrl(`${BASE}?embed=${v}`), { scenario: null, errors: [], embed: false, plots: PLOTS });
  const r = readUrl(`${BASE}?embed=${encodeURIComponent('<script>' + 'y'.repeat(500))}`);
  assert.equal(r.embed, false);
  assert.equal(r.errors.length, 1);
  assert.match(r.errors[0], /^Ignored embed=<script>y+…: use embed=1 or embed=0\.$/);
  assert.ok(r.errors[0].length < 140, 'long values are truncated');
});

test('plots: unknown names ignored with a message, known ones kept in page order', () => {
  const r = readUrl(`${BASE}?plots=theta,<b>x</b>,path,,theta`);
  assert.deepEqual(r.plots, ['path', 'theta']);
  assert.equal(r.errors.length, 1);
  assert.match(r.errors[0], /unknown plots <b>x<\/b>; allowed: path, states, theta, errors, forecast, sweep, family, tables/);
  const none = readUrl(`${BASE}?plots=nothing`);
  assert.deepEqual(none.plots, PLOTS, 'no valid name: all plots');
  assert.deepEqual(readUrl(`${BASE}?plots=`).plots, PLOTS);
});

test('the returned plots list is a copy', () => {
  const r = readUrl(BASE);
  r.plots.push('x');
  assert.deepEqual(PLOTS, ['path', 'states', 'theta', 'errors', 'forecast', 'sweep', 'family', 'tables']);
});

test('an unparsable address', () => {
  const r = readUrl('not a url');
  assert.equal(r.scenario, null);
  assert.deepEqual(r.errors, ['The address could not be parsed.']);
});

test('?preset=NAME: a known preset, an unknown one as a readable message, none', async () => {
  const { readPreset } = await import('../../www/url.js');
  const names = ['paper', 'case2', 'nine-case2'];
  assert.deepEqual(readPreset(`${BASE}?preset=nine-case2`, names), { preset: 'nine-case2', error: null });
  assert.deepEqual(readPreset(BASE, names), { preset: null, error: null });
  const bad = readPreset(`${BASE}?preset=${encodeURIComponent('<b>x</b>')}`, names);
  assert.equal(bad.preset, null);
  assert.match(bad.error, /Ignored preset=<b>x<\/b>: use one of paper, case2, nine-case2/);
});

test('short links: the nearest preset and only the differing fields; overlay reads them back', async () => {
  const { shortLink, overlay, diff } = await import('../../www/url.js');
  const paper = { seed: 1, horizon: 100, reference: { yaw: { constant: 0 } }, cases: { a: { enabled: true, g: [1, 2] }, b: { enabled: true } } };
  const nine = { ...structuredClone(paper), horizon: 200, reference: { yaw: { sine: { amplitude: 0.5 } } } };
  const presets = { paper, nine };
  const s = structuredClone(nine);
  s.seed = 7;
  s.cases.a.g = [1, 5];
  const link = shortLink('http://h/p/', s, presets, new URLSearchParams('embed=1'));
  const u = new URL(link);
  assert.equal(u.searchParams.get('preset'), 'nine');
  assert.equal(u.searchParams.get('embed'), '1');
  const part = JSON.parse(decodeURIComponent(u.hash.slice(3)));
  assert.deepEqual(part, { seed: 7, cases: { a: { g: [1, 5] } } });
  assert.deepEqual(overlay(nine, part), s);
  // Equal to a preset: no hash at all.
  assert.equal(shortLink('http://h/p/', structuredClone(paper), presets), 'http://h/p/?preset=paper');
  // Another variant of a one-key object round-trips.
  const t = structuredClone(paper);
  t.reference.yaw = { sine: { amplitude: 1 } };
  assert.deepEqual(overlay(paper, diff(paper, t)), t);
  // A preset with a field the scenario lacks (the intent preset's switch, turned off) cannot
  // carry it: the whole scenario, no preset.
  const intent = { ...structuredClone(paper), reference: { yaw: { constant: 0 }, switch: { at: 60 } } };
  const off = structuredClone(paper);
  off.seed = 2;
  const { carries, sameValue } = await import('../../www/url.js');
  assert.equal(carries(intent, diff(intent, off), off), false);
  assert.equal(carries(paper, diff(paper, off), off), true);
  const only = shortLink('http://h/p/', off, { intent });
  assert.equal(new URL(only).searchParams.get('preset'), null);
  assert.deepEqual(JSON.parse(decodeURIComponent(new URL(only).hash.slice(3))), off);
  assert.equal(new URL(shortLink('http://h/p/', off, { intent, paper })).searchParams.get('preset'), 'paper');
  // sameValue: key order does not matter, types and lengths do.
  assert.equal(sameValue({ a: 1, b: [1, { c: 2 }] }, { b: [1, { c: 2 }], a: 1 }), true);
  assert.equal(sameValue({ a: 1 }, { a: 1, b: undefined }), false);
  assert.equal(sameValue([1, 2], [1, 2, 3]), false);
  assert.equal(sameValue({ a: '1' }, { a: 1 }), false);
  assert.equal(sameValue(null, {}), false);
});

test('embed options: cases, tab, t, autoplay, controls read and checked; bad values named with the allowed ones', async () => {
  const { readEmbedOptions, startTime } = await import('../../www/url.js');
  const ctx = { embed: true, plots: ['path', 'theta'], caseNumbers: [1, 2, 3, 4, 5] };
  const good = readEmbedOptions(`${BASE}?embed=1&plots=path,theta&cases=3,1&tab=theta&t=12.5&autoplay=1&controls=0`, ctx);
  assert.deepEqual(good, { cases: [1, 3], tab: 'theta', t: 12.5, autoplay: true, controls: false, errors: [] });
  assert.deepEqual(readEmbedOptions(`${BASE}?embed=1`, ctx), { cases: null, tab: null, t: null, autoplay: false, controls: true, errors: [] });
  const bad = readEmbedOptions(`${BASE}?embed=1&cases=1,9&tab=tables&t=-1&autoplay=yes&controls=<b>`, ctx);
  assert.deepEqual([bad.cases, bad.tab, bad.t, bad.autoplay, bad.controls], [null, null, null, false, true]);
  assert.equal(bad.errors.length, 5);
  assert.match(bad.errors[0], /^Ignored cases=1,9: use a comma list of case numbers among 1, 2, 3, 4, 5\.$/);
  assert.match(bad.errors[1], /^Ignored tab=tables: use one of the panels shown \(path, theta\)\.$/);
  assert.match(bad.errors[2], /^Ignored t=-1: use a time in seconds/);
  assert.match(bad.errors[3], /^Ignored autoplay=yes: use autoplay=1 or autoplay=0\.$/);
  assert.match(bad.errors[4], /^Ignored controls=<b>: use controls=1 or controls=0\.$/);
  for (const t of ['', 'NaN', 'Infinity', '1e400', '12s']) assert.equal(readEmbedOptions(`${BASE}?embed=1&t=${encodeURIComponent(t)}`, ctx).errors.length, 1, t);
  // Outside an embed only `cases` applies; the others are named as ignored.
  const page = readEmbedOptions(`${BASE}?cases=2&t=3&tab=path`, { ...ctx, embed: false });
  assert.deepEqual([page.cases, page.t, page.tab], [[2], null, null]);
  assert.deepEqual(page.errors, ['Ignored tab=path, t=3: they apply only to an embed (embed=1).']);
  assert.deepEqual(startTime(null, 100), { t: 100, error: null });
  assert.deepEqual(startTime(40, 100), { t: 40, error: null });
  assert.match(startTime(140, 100).error, /^Ignored t=140: beyond the scenario's horizon of 100 s; use a time in \[0, 100\]\.$/);
});
