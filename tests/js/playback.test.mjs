// Unit tests of www/playback.js (no browser, no wasm): an embed's playhead shows a prefix of
// its finished run.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { storeUntil } from '../../www/playback.js';
import { emptyStore, appendHistory } from '../../www/state.js';

const infos = [{ number: 1, theory: ['lyapunov'] }, { number: 2, theory: ['lyapunov'] }];

function store(n, short = n) {
  const s = emptyStore(infos);
  const series = (k, m = n) => Array.from({ length: m }, (_, i) => k + i);
  const cs = (m) => ({ w: Array.from({ length: 6 }, (_, i) => series(i, m)), thetaHat: Array.from({ length: 9 }, (_, i) => series(i, m)), theory: { lyapunov: series(0, m) } });
  appendHistory(s, infos, {
    t: Array.from({ length: n }, (_, i) => i * 0.5),
    q: Array.from({ length: 6 }, (_, i) => series(i)),
    y: Array.from({ length: 6 }, (_, i) => series(i)),
    cases: { 1: cs(n), 2: cs(short) },
  });
  return s;
}

test('the store up to the playhead: every series cut at t ≤ time; a shorter (diverged) case stays shorter', () => {
  const s = store(10, 3);
  const cut = storeUntil(s, 2);
  assert.equal(cut.n, 5);
  assert.deepEqual(cut.t, [0, 0.5, 1, 1.5, 2]);
  assert.ok(cut.q.every((a) => a.length === 5) && cut.y.every((a) => a.length === 5));
  assert.ok(cut.w[0].every((a) => a.length === 5) && cut.thetaHat[0].every((a) => a.length === 5));
  assert.ok(cut.w[1].every((a) => a.length === 3), 'the diverged case keeps its 3 samples');
  assert.equal(cut.theory[0].lyapunov.length, 5);
  assert.equal(s.t.length, 10, 'the full run is not changed');
  assert.equal(storeUntil(s, 100), s, 'past the end: the whole run');
  assert.equal(storeUntil(s, -1).n, 0);
});

test('an embed asks its worker for the series its panels draw; the full page for all', async () => {
  const { historyParts } = await import('../../www/runner.js');
  assert.equal(historyParts({ embed: false, plots: ['theta'] }), null);
  assert.deepEqual(historyParts({ embed: true, plots: ['theta'] }), ['thetaHat']);
  assert.deepEqual(historyParts({ embed: true, plots: ['forecast', 'tables'] }), []);
  assert.deepEqual(historyParts({ embed: true, plots: ['path', 'errors'] }).sort(), ['q', 'theory', 'w', 'y']);
});
