// Controls of the paper's future work: the drone's parameter changes
// (`plant.events`), the forecasts (`forecast`), the intent-change detector (`alarm`) and the
// intent change it detects (`reference.switch`). Built
// with the helpers of controls.js (the same fields, `data-path` and messages), and, like
// every control, only through the one scenario state: each edit changes a copy of the
// scenario in effect, the core validates it, the URL carries it. Nothing is interpreted here.
// Importable in Node (no DOM at module level): `DEFAULTS`, `parseList` and `newSwitch` are
// unit-tested against the core.

/**
 * The core's defaults of the fields the normalized scenario leaves out while they are at
 * their defaults (`ForecastConfig::default`, `AlarmConfig::default`): an edit of one of their
 * fields starts from these. tests/js/extras.test.mjs checks them against the core.
 */
export const DEFAULTS = Object.freeze({
  forecast: { enabled: false, every: 1, horizons: [1, 2, 5], start: 50 },
  alarm: { enabled: false, window: 0.5, baseline: 20, threshold: 4, start: 30, floor: [1e-3, 1e-3, 1e-3, 1e-4, 1e-4, 1e-4], hold: false },
});

/** The physical quantities an event may scale (`Scale` in src/schedule.rs), with their labels. */
export const FACTORS = [
  ['mass', 'mass ×'],
  ['drag', 'drag ×'],
  ['ixx', 'Ixx ×'],
  ['iyy', 'Iyy ×'],
  ['izz', 'Izz ×'],
];

/** The `intent` preset's new position (src/scenario/presets.rs): a hover at the circle's centre, 1 m up (m). */
export const SWITCH_HOVER = Object.freeze([-2, 0, 2]);

/**
 * The reference switch the “Intent change” control turns on (`reference.switch`): at 60 % of
 * the horizon (the intent preset's 60 s of 100 s), to a hover at `SWITCH_HOVER`.
 * @param {number} horizon (s)
 * @returns {{ at: number, position: { hover: number[] } }}
 */
export function newSwitch(horizon) {
  return { at: Math.round(horizon * 0.6 * 100) / 100, position: { hover: [...SWITCH_HOVER] } };
}

/**
 * A comma (or space) separated list of numbers, "1, 2, 5" → `{ values: [1, 2, 5] }`; an item
 * that is not a finite number → `{ error }` naming it. The core checks the values' ranges.
 * @param {string} text
 * @returns {{ values?: number[], error?: string }}
 */
export function parseList(text) {
  const items = text.split(/[\s,;]+/).filter((x) => x !== '');
  if (!items.length) return { error: 'give at least one number (a comma list, e.g. “1, 2, 5”)' };
  const values = [];
  for (const [i, x] of items.entries()) {
    const v = Number(x);
    if (!Number.isFinite(v)) return { error: `item ${i + 1}, “${x.length > 16 ? x.slice(0, 16) + '…' : x}”, is not a finite number (a comma list, e.g. “1, 2, 5”)` };
    values.push(v);
  }
  return { values };
}

/** `o[key]` as a full object: the core's default with `o[key]`'s fields over it. */
function filled(o, key) {
  o[key] = { ...structuredClone(DEFAULTS[key]), ...(o[key] ?? {}) };
  return o[key];
}

/** A new event after the last one (sorted, not overlapping), inside the horizon. */
function newEvent(s, kind) {
  const events = s.plant.events ?? [];
  const last = events[events.length - 1];
  const end = last ? (last.at ?? last.to ?? 0) : 0;
  const h = s.horizon;
  const round = (v) => Math.round(v * 100) / 100;
  if (kind === 'ramp') {
    const from = round(end + (h - end) / 3);
    return { from, to: round(end + (2 * (h - end)) / 3), scale: { drag: 1.5 } };
  }
  return { at: round(end + (h - end) / 2), scale: { mass: 0.7 } };
}

/**
 * The four sections. `h`: the helpers every section of the controls is built with
 * (controls.js `controlKit`: `el`, `number`, `checkbox`, `section`, `help`, `edit`,
 * `onChange`, `uid`, …).
 * @param {object} s the scenario in effect (a copy)
 * @param {object} h
 * @returns {HTMLElement[]}
 */
export function extraSections(s, h) {
  return [eventsSection(s, h), forecastSection(s, h), alarmSection(s, h), switchSection(s, h)];
}

/** A text field for a number that may be absent (empty = the field is left out). */
function optionalNumber(s, path, label, full, { el, edit, onChange, uid, get, set, clear }) {
  const id = `c${uid()}`;
  const input = el('input', { id, type: 'text', 'data-path': path, 'data-label': full, 'aria-label': full, inputmode: 'decimal', autocomplete: 'off', spellcheck: 'false', placeholder: '1' });
  const v = get(s);
  input.value = v === undefined || v === null ? '' : String(v);
  input.addEventListener('change', () => {
    const t = input.value.trim();
    if (t === '') {
      edit((o) => clear(o), { path, label: full });
      return;
    }
    const n = Number(t);
    if (!Number.isFinite(n)) onChange(null, { path, label: full, text: t });
    else edit((o) => set(o, n), { path, label: full });
  });
  return el('div', { class: 'field' }, el('label', { for: id, text: label }), input);
}

function eventsSection(s, h) {
  const { el, number, section, help, edit } = h;
  const events = s.plant.events ?? [];
  const box = el('div', { class: 'events' });
  events.forEach((e, i) => {
    const base = `plant.events[${i}]`;
    const name = `Event ${i + 1}`;
    const isRamp = e.at === undefined && (e.from !== undefined || e.to !== undefined);
    const row = el('div', { class: 'event-row', 'data-event': String(i) });
    const kindId = `c${h.uid()}`;
    const kind = el('select', { id: kindId, 'data-path': `${base}.kind`, 'aria-label': `${name}: step or ramp` },
      el('option', { value: 'step', text: 'step at' }),
      el('option', { value: 'ramp', text: 'ramp from–to' }));
    kind.value = isRamp ? 'ramp' : 'step';
    kind.addEventListener('change', () => edit((o) => {
      const ev = o.plant.events[i];
      if (kind.value === 'ramp') {
        const at = ev.at ?? 0;
        o.plant.events[i] = { from: at, to: Math.round(((at + o.horizon) / 2) * 100) / 100, scale: ev.scale };
      } else {
        o.plant.events[i] = { at: ev.from ?? 0, scale: ev.scale };
      }
    }, { structural: true }));
    const head = el('div', { class: 'event-head' }, el('label', { for: kindId, text: name }), kind);
    const rm = el('button', { type: 'button', class: 'small', title: `Remove event ${i + 1}`, text: '✕' });
    rm.setAttribute('aria-label', `Remove event ${i + 1}`);
    rm.addEventListener('click', () => edit((o) => {
      o.plant.events.splice(i, 1);
      if (!o.plant.events.length) delete o.plant.events;
    }, { structural: true }));
    head.appendChild(rm);
    row.appendChild(head);
    const times = el('div', { class: 'event-times' });
    if (isRamp) {
      times.append(number(`${base}.from`, 'from (s)', { full: `${name}: ramp from (s)` }), number(`${base}.to`, 'to (s)', { full: `${name}: ramp to (s)` }));
    } else {
      times.append(number(`${base}.at`, 'at (s)', { full: `${name}: step at (s)` }));
    }
    row.appendChild(times);
    const factors = el('div', { class: 'event-factors' });
    for (const [k, l] of FACTORS) {
      factors.appendChild(optionalNumber(s, `${base}.scale.${k}`, l, `${name}: ${l.replace(' ×', '')} factor`, {
        ...h,
        get: (o) => o.plant.events[i].scale?.[k],
        set: (o, v) => { (o.plant.events[i].scale ||= {})[k] = v; },
        clear: (o) => { delete o.plant.events[i].scale?.[k]; },
      }));
    }
    row.appendChild(factors);
    box.appendChild(row);
  });
  const bar = el('div', { class: 'event-add' });
  for (const [kind, text] of [['step', '+ step'], ['ramp', '+ ramp']]) {
    const b = el('button', { type: 'button', class: 'small', 'data-add-event': kind, text });
    b.addEventListener('click', () => edit((o) => { (o.plant.events ||= []).push(newEvent(o, kind)); }, { structural: true }));
    bar.appendChild(b);
  }
  box.appendChild(bar);
  return section('Drone changes (plant.events)', false,
    help('Steps and ramps of the true drone’s physical quantities during the flight (a payload dropped, a drag drift); only the simulated drone changes, the estimators are not told. A factor multiplies the quantity (empty = unchanged; factors of successive events compound); events must be sorted and must not overlap. With events, the θ̂ plots draw the true Θ(t) and the tables get a tracking table (recovery time, peak and integrated error per event, case and parameter).'),
    box);
}

function forecastSection(s, h) {
  const { el, number, checkbox, section, help, edit, onChange } = h;
  const f = { ...DEFAULTS.forecast, ...(s.forecast ?? {}) };
  const view = structuredClone(s);
  view.forecast = f;
  const parts = [help('Every “every” seconds from “start” on, each case’s inferred state (w, ẇ) and Θ̂ are rolled forward under the known controller, reference and η to each horizon and scored against the drone’s true future, beside the same state rolled with the true Θ and a constant-velocity extrapolation of the measurements: the forecast table, the forecast-error plot and the ghost curves on the 3-D path. Turning it on with a start beyond the horizon starts it at half the horizon.')];
  // Enabling starts from the core's defaults, with a start the run reaches.
  parts.push(checkbox('forecast.enabled', 'forecast the inferred trajectories', {
    scenario: view,
    fill: 'forecast',
    then: (o, on) => { if (on && o.forecast.start > o.horizon) o.forecast.start = Math.round((o.horizon / 2) * 100) / 100; },
  }));
  parts.push(number('forecast.every', 'every (s)', { full: 'Forecasts: every (s)', scenario: view, fill: 'forecast' }));
  parts.push(number('forecast.start', 'from t ≥ (s)', { full: 'Forecasts: first at t (s)', scenario: view, fill: 'forecast' }));
  const id = `c${h.uid()}`;
  const full = 'Forecasts: horizons (s, comma list)';
  const input = el('input', { id, type: 'text', 'data-path': 'forecast.horizons', 'data-label': full, 'aria-label': full, autocomplete: 'off', spellcheck: 'false' });
  input.value = f.horizons.join(', ');
  input.addEventListener('change', () => {
    const r = parseList(input.value);
    if (r.error) onChange(null, { path: 'forecast.horizons', label: full, text: input.value.trim(), message: r.error });
    else edit((o) => { filled(o, 'forecast').horizons = r.values; }, { path: 'forecast.horizons', label: full });
  });
  parts.push(el('div', { class: 'field' }, el('label', { for: id, text: 'horizons (s)' }), input));
  return section('Forecasts (forecast)', false, ...parts);
}

function alarmSection(s, h) {
  const { number, checkbox, section, help } = h;
  const view = structuredClone(s);
  view.alarm = { ...DEFAULTS.alarm, ...(s.alarm ?? {}) };
  return section('Intent-change alarm (alarm)', false,
    help('A windowed χ² test on each case’s output error, normalized by its own baseline: an alarm when the statistic over “window” exceeds “threshold” × the baseline, from “start” on. Give the drone an intent change (the next section, reference.switch; the intent preset has one) to see a detection delay.'),
    checkbox('alarm.enabled', 'run the detector on every case', { scenario: view, fill: 'alarm' }),
    number('alarm.threshold', 'threshold (× baseline)', { full: 'Alarm: threshold (× baseline)', scenario: view, fill: 'alarm' }),
    number('alarm.window', 'window (s)', { full: 'Alarm: window (s)', scenario: view, fill: 'alarm' }),
    number('alarm.start', 'from t ≥ (s)', { full: 'Alarm: first at t (s)', scenario: view, fill: 'alarm' }),
    checkbox('alarm.hold', 'hold each case’s estimates from its first alarm (its model no longer flies the drone’s reference)', { scenario: view, fill: 'alarm' }));
}

/** The position references a switch may fly (`PositionReference` in src/reference.rs). */
const SWITCH_POSITIONS = [['hover', 'hover at (x, y, z)'], ['paper', 'the paper’s circle']];

function switchSection(s, h) {
  const { el, number, section, help, edit, uid } = h;
  const sw = s.reference.switch;
  const parts = [help('From time T on, the simulated drone flies another position reference (ψᵈ unchanged) while every estimator’s model keeps the assumed one: the intent change the alarm detects (with the alarm on, its table gives the detection delay). Off: no switch, the field is not in the scenario. T must lie within the horizon.')];
  const id = `c${uid()}`;
  const label = 'Intent change: the drone switches its reference at T';
  const box = el('input', { id, type: 'checkbox', 'data-path': 'reference.switch', 'data-label': label });
  box.checked = !!sw;
  box.addEventListener('change', () => edit((o) => {
    if (box.checked) o.reference.switch = newSwitch(o.horizon);
    else delete o.reference.switch;
  }, { path: 'reference.switch', label, structural: true }));
  parts.push(el('div', { class: 'field check' }, box, el('label', { for: id, text: 'the drone switches its reference at T' })));
  if (sw) {
    parts.push(number('reference.switch.at', 'at T (s)', { full: 'Intent change: switch at T (s)' }));
    const hover = sw.position && typeof sw.position === 'object' && 'hover' in sw.position;
    const selId = `c${uid()}`;
    const sel = el('select', { id: selId, 'data-path': 'reference.switch.position', 'aria-label': 'Intent change: new position reference' },
      ...SWITCH_POSITIONS.map(([value, text]) => el('option', { value, text })));
    sel.value = hover ? 'hover' : 'paper';
    sel.addEventListener('change', () => edit((o) => {
      o.reference.switch.position = sel.value === 'hover' ? { hover: [...SWITCH_HOVER] } : 'paper';
    }, { structural: true }));
    parts.push(el('div', { class: 'field' }, el('label', { for: selId, text: 'then flies' }), sel));
    if (hover) {
      const v = el('div', { class: 'vector' });
      ['x', 'y', 'z'].forEach((c, i) => v.appendChild(number(`reference.switch.position.hover[${i}]`, `${c} (m)`, { full: `Intent change: hover ${c} (m)` })));
      parts.push(v);
    }
  }
  return section('Intent change (the drone leaves the assumed mission)', false, ...parts);
}

/** For controls.js: makes `o[fill]` a full object (the core's defaults under it) before an edit. */
export function fillDefaults(o, fill) {
  if (fill) filled(o, fill);
}
