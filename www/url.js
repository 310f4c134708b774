// Shareable state: the complete scenario lives in the URL hash as `#s=<URI-encoded JSON>`;
// the view options live in the query: `?embed=1&plots=path,states,theta,errors,tables`.
// Nothing read from the URL is ever inserted as HTML: it is parsed here, validated by the
// WebAssembly core, and shown only through textContent.

/** Plots that `?plots=` may select, in page order. */
export const PLOTS = ['path', 'states', 'theta', 'errors', 'sweep', 'tables'];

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
