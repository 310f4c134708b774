// Shareable state: the complete scenario lives in the URL hash as `#s=<URI-encoded JSON>`;
// the view options live in the query: `?embed=1&plots=path,states,theta,errors,forecast,sweep,family,tables`.
// Nothing read from the URL is ever inserted as HTML: it is parsed here, validated by the
// WebAssembly core, and shown only through textContent.
import { isObject } from './util.js';

/** Plots that `?plots=` may select, in page order. */
export const PLOTS = ['path', 'states', 'theta', 'errors', 'forecast', 'sweep', 'family', 'tables'];

/** Longest hash accepted (characters); a complete scenario is about 3 000. */
export const MAX_HASH = 40000;

/** The hash fragment (without '#') that stores `scenario`. */
export function encodeScenario(scenario) {
  return 's=' + encodeURIComponent(JSON.stringify(scenario));
}

function truncate(text, n = 80) {
  const s = String(text);
  return s.length > n ? s.slice(0, n) + '…' : s;
}

/**
 * Reads the view options and the scenario from a URL.
 * Returns { scenario (object or null), errors (strings), embed (bool), plots (names) }.
 * `scenario` is only parsed here, not validated: the caller validates it with the core.
 */
export function readUrl(href) {
  const errors = [];
  let url;
  try {
    url = new URL(href);
  } catch {
    return { scenario: null, errors: ['The address could not be parsed.'], embed: false, plots: PLOTS.slice() };
  }
  const q = url.searchParams;
  const embedRaw = q.get('embed');
  const embed = embedRaw === '1' || embedRaw === 'true';
  if (embedRaw !== null && !embed && embedRaw !== '0' && embedRaw !== 'false') {
    errors.push(`Ignored embed=${truncate(embedRaw)}: use embed=1 or embed=0.`);
  }
  let plots = PLOTS.slice();
  const plotsRaw = q.get('plots');
  if (plotsRaw !== null) {
    const asked = plotsRaw.split(',').map((p) => p.trim()).filter(Boolean);
    const bad = asked.filter((p) => !PLOTS.includes(p));
    const good = asked.filter((p) => PLOTS.includes(p));
    if (bad.length) {
      errors.push(`Ignored unknown plots ${truncate(bad.join(', '))}; allowed: ${PLOTS.join(', ')}.`);
    }
    if (good.length) plots = PLOTS.filter((p) => good.includes(p));
  }
  let scenario = null;
  const hash = url.hash.startsWith('#') ? url.hash.slice(1) : url.hash;
  if (hash) {
    if (hash.length > MAX_HASH) {
      errors.push(`The link's scenario is ${hash.length} characters long (at most ${MAX_HASH}); showing the defaults.`);
    } else {
      const params = new URLSearchParams(hash);
      const raw = params.get('s');
      if (raw === null) {
        errors.push('The link has a fragment but no scenario (expected #s=…); showing the defaults.');
      } else {
        try {
          const v = JSON.parse(raw);
          if (v === null || typeof v !== 'object' || Array.isArray(v)) {
            errors.push("The link's scenario is not a JSON object; showing the defaults.");
          } else {
            scenario = v;
          }
        } catch (e) {
          errors.push(`The link's scenario is not valid JSON (${truncate(e.message)}); showing the defaults.`);
        }
      }
    }
  }
  return { scenario, errors, embed, plots };
}

/**
 * The `?preset=NAME` of a URL, checked against the core's `presetNames()`:
 * `{ preset: NAME | null, error: message | null }` (an unknown name is an error, shown as text).
 * @param {string} href
 * @param {string[]} names
 */
export function readPreset(href, names) {
  let raw;
  try {
    raw = new URL(href).searchParams.get('preset');
  } catch {
    return { preset: null, error: null };
  }
  if (raw === null) return { preset: null, error: null };
  if (names.includes(raw)) return { preset: raw, error: null };
  return { preset: null, error: `Ignored preset=${truncate(raw, 40)}: use one of ${names.join(', ')}.` };
}

/**
 * `partial` laid over `base`: objects field by field, anything else (arrays too) replaced;
 * a one-key object whose key differs from `base`'s (another variant) replaces it whole.
 * How a short link's `#s=` is read with `?preset=`.
 * @param {unknown} base
 * @param {unknown} partial
 */
export function overlay(base, partial) {
  if (!isObject(base) || !isObject(partial)) return structuredClone(partial);
  const keys = Object.keys(partial);
  if (Object.keys(base).length === 1 && keys.length === 1 && !(keys[0] in base)) return structuredClone(partial);
  const out = structuredClone(base);
  for (const k of keys) out[k] = k in base ? overlay(base[k], partial[k]) : structuredClone(partial[k]);
  return out;
}

/**
 * Deep equality of two JSON values, objects field by field whatever their key order.
 * @param {unknown} a
 * @param {unknown} b
 */
export function sameValue(a, b) {
  if (Array.isArray(a) || Array.isArray(b)) return Array.isArray(a) && Array.isArray(b) && a.length === b.length && a.every((x, i) => sameValue(x, b[i]));
  if (isObject(a) || isObject(b)) {
    if (!isObject(a) || !isObject(b)) return false;
    const ka = Object.keys(a);
    return ka.length === Object.keys(b).length && ka.every((k) => Object.hasOwn(b, k) && sameValue(a[k], b[k]));
  }
  return a === b;
}

/**
 * Whether `overlay(base, partial)` is `s`: a field of `base` that `s` lacks (an optional
 * field removed, e.g. the intent preset's `reference.switch` turned off) cannot be written
 * as a partial over `base`, so such a `base` cannot carry `s`.
 * @param {unknown} base
 * @param {unknown} partial
 * @param {unknown} s
 */
export function carries(base, partial, s) {
  return sameValue(overlay(base, partial), s);
}

/**
 * The fields of `s` that differ from `base` (objects field by field, arrays whole), so that
 * `overlay(base, diff(base, s))` equals `s`; `{}` when equal. Both are normalized scenarios
 * (the same fields).
 */
export function diff(base, s) {
  if (!isObject(base) || !isObject(s)) return structuredClone(s);
  const out = {};
  for (const k of Object.keys(s)) {
    if (JSON.stringify(base[k]) === JSON.stringify(s[k])) continue;
    out[k] = k in base && isObject(base[k]) && isObject(s[k]) && !(Object.keys(s[k]).length === 1 && !(Object.keys(s[k])[0] in base[k])) ? diff(base[k], s[k]) : structuredClone(s[k]);
  }
  return out;
}

/**
 * The preset (of `presets`, `{ id: scenario }`) that `scenario` differs least from and that
 * can carry the difference, as `{ id, d }` (`d`: the differing fields), or null.
 */
export function nearest(scenario, presets) {
  let best = null;
  for (const [id, p] of Object.entries(presets)) {
    const d = diff(p, scenario);
    if (!carries(p, d, scenario)) continue;
    const len = JSON.stringify(d).length;
    if (!best || len < best.len) best = { id, d, len };
  }
  return best;
}

/**
 * The shortest share link for `scenario`: the preset (of `presets`, `{ id: scenario }`)
 * it differs least from, as `?preset=ID`, and only the differing fields in `#s=` (a preset
 * with a field the scenario lacks cannot carry it: the whole scenario, no preset). `query`
 * holds other query parameters to keep (e.g. embed=1&plots=…).
 * @param {string} base the page's address without query and hash
 * @param {object} scenario
 * @param {Record<string, object>} presets
 * @param {URLSearchParams} [query]
 */
export function shortLink(base, scenario, presets, query = new URLSearchParams()) {
  const best = nearest(scenario, presets);
  const q = new URLSearchParams(query);
  q.delete('preset');
  if (best) q.set('preset', best.id);
  const qs = q.toString();
  const hash = best && Object.keys(best.d).length === 0 ? '' : '#' + encodeScenario(best ? best.d : scenario);
  return `${base}${qs ? '?' + qs : ''}${hash}`;
}

/** The embed's own query parameters (besides `embed`, `plots` and `preset`). */
export const EMBED_PARAMS = ['tab', 't', 'autoplay', 'controls'];

const FLAG = { 1: true, true: true, 0: false, false: false };

/**
 * The query parameters a docs author sets on an embed, checked: `cases` (a comma list of
 * case numbers among `caseNumbers`: the cases run and shown), `tab` (the panel shown first,
 * one of `plots`), `t` (the clock's start, s ≥ 0), `autoplay` and `controls` (1/true or
 * 0/false). A bad value is left out with a message naming the parameter and the allowed
 * values; `tab`, `t`, `autoplay` and `controls` apply only to an embed.
 * Returns `{ cases: number[] | null, tab, t (null: the end of the run), autoplay, controls, errors }`.
 * @param {string} href
 * @param {{ embed: boolean, plots: string[], caseNumbers: number[] }} ctx
 */
export function readEmbedOptions(href, { embed, plots, caseNumbers }) {
  const out = { cases: null, tab: null, t: null, autoplay: false, controls: true, errors: [] };
  let q;
  try {
    q = new URL(href).searchParams;
  } catch {
    return out;
  }
  const casesRaw = q.get('cases');
  if (casesRaw !== null) {
    const asked = casesRaw.split(',').map((c) => c.trim()).filter(Boolean);
    const nums = asked.map(Number);
    if (asked.length && nums.every((n) => caseNumbers.includes(n))) out.cases = caseNumbers.filter((n) => nums.includes(n));
    else out.errors.push(`Ignored cases=${truncate(casesRaw, 40)}: use a comma list of case numbers among ${caseNumbers.join(', ')}.`);
  }
  const given = EMBED_PARAMS.filter((p) => q.get(p) !== null);
  if (!embed) {
    if (given.length) out.errors.push(`Ignored ${given.map((p) => `${p}=${truncate(q.get(p), 20)}`).join(', ')}: ${given.length > 1 ? 'they apply' : 'it applies'} only to an embed (embed=1).`);
    return out;
  }
  const tab = q.get('tab');
  if (tab !== null) {
    if (plots.includes(tab)) out.tab = tab;
    else out.errors.push(`Ignored tab=${truncate(tab, 40)}: use one of the panels shown (${plots.join(', ')}).`);
  }
  const t = q.get('t');
  if (t !== null) {
    const v = t.trim() === '' ? NaN : Number(t);
    if (Number.isFinite(v) && v >= 0) out.t = v;
    else out.errors.push(`Ignored t=${truncate(t, 20)}: use a time in seconds, at least 0 and at most the scenario's horizon.`);
  }
  for (const name of ['autoplay', 'controls']) {
    const raw = q.get(name);
    if (raw === null) continue;
    if (raw in FLAG) out[name] = FLAG[raw];
    else out.errors.push(`Ignored ${name}=${truncate(raw, 20)}: use ${name}=1 or ${name}=0.`);
  }
  return out;
}

/**
 * The embed's start time `t` (from `readEmbedOptions`) within a scenario of `horizon`
 * seconds: `{ t, error }`; the horizon when `t` is null, with a message when it lies beyond.
 * @param {number | null} t
 * @param {number} horizon
 */
export function startTime(t, horizon) {
  if (t === null) return { t: horizon, error: null };
  if (t <= horizon) return { t, error: null };
  return { t: horizon, error: `Ignored t=${t}: beyond the scenario's horizon of ${horizon} s; use a time in [0, ${horizon}].` };
}
