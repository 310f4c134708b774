// The scenario controls. Every input carries `data-path`, the same field path the core's
// validation errors name (e.g. `cases.admittance.lambda2[2]`), so an error can be shown at
// its control. Values are never interpreted here: the core validates every change.
//
// One state: every edit starts from the scenario in effect (`ctx.scenario`, the last valid
// one), changes one field and hands the copy to `onChange`; the JSON editor shows the same
// scenario (`syncEditor`) and its Apply merges only the fields edited in it (`applyEdits`).
import { formatJson, applyEdits } from './jsonedit.js';
import { extraSections, fillDefaults } from './extras.js';

// The per-case sections are built from the core's caseInfo() and the case's own fields in
// the scenario, so a case added to the core gets its controls with no edit here.
const CHANNELS = [
  ['force', 'F'],
  ['tau_phi', 'τφ'],
  ['tau_theta', 'τθ'],
  ['tau_psi', 'τψ'],
];

function el(tag, attrs = {}, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === 'text') e.textContent = v;
    else if (k === 'class') e.className = v;
    else if (v !== undefined && v !== null && v !== false) e.setAttribute(k, v === true ? '' : v);
  }
  for (const c of children) if (c) e.appendChild(c);
  return e;
}

/** Reads `path` like "a.b[2].c" from an object. */
export function getPath(obj, path) {
  return tokens(path).reduce((o, k) => (o == null ? undefined : o[k]), obj);
}

/** Sets `path` like "a.b[2].c" in an object, in place. */
export function setPath(obj, path, value) {
  const ks = tokens(path);
  let o = obj;
  for (const k of ks.slice(0, -1)) o = o[k];
  o[ks[ks.length - 1]] = value;
}

function tokens(path) {
  return path.replace(/\[(\d+)\]/g, '.$1').split('.').filter(Boolean).map((k) => (/^\d+$/.test(k) ? Number(k) : k));
}

/** Headings of the known per-case fields; another field is shown under its own name. */
const CASE_FIELDS = {
  gamma: 'Γ (diagonal; 0 freezes)',
  lambda1: 'Λ1 (1/s)',
  lambda2: 'Λ2 (1/s), ≠ Λ1',
  lambda: 'Λ (1/s)',
  prior_sd_relative: 'prior 1-σ of Θ(0), relative to |Θ̂(0)|',
  prior_sd_absolute: 'prior 1-σ of Θ(0), smallest (absolute)',
  prior_sd_g: 'prior 1-σ of g, relative (0: g known, held at the prior)',
  initial_velocity_sd: '1-σ of q̇(0) when q̇ is not measured',
  accel_noise: 'process noise σ_a on q̈ (per √Hz)',
  parameter_walk: 'random walk on Θ (prior σ per √s)',
};

/**
 * Renders the controls for `scenario` into `root`. Every edit calls
 * `onChange(next, { path, label, structural, text })`: `next` is a deep copy of
 * `ctx.scenario` (the scenario in effect) with the one edited field changed, `path` and
 * `label` name the edited control (`label` in words, with its section); a text that is not a
 * finite number is passed as `next = null` and `text`. The JSON editor calls
 * `onChange(next, { structural: true, editor: true })`. `ctx.infos` (caseInfo) and
 * `ctx.labels` (θ and coordinate names) come from the core; `ctx.nextControlId` numbers the
 * controls' ids. Open sections stay open.
 * @param {HTMLElement} root
 * @param {object} scenario
 * @param {Function} onChange
 * @param {{ infos: object[], labels: object, scenario: object, presets: object[], nextControlId: number }} ctx the page's state
 */
export function renderControls(root, scenario, onChange, ctx) {
  const s = structuredClone(scenario);
  const h = controlKit(root, s, onChange, ctx);
  root.replaceChildren();
  // Built in page order (the controls' ids are numbered in it).
  root.append(
    el('h2', { class: 'controls-title', text: 'Scenario controls' }),
    runSection(h),
    droneSection(s, h),
    yawSection(s, h),
    noiseSection(h),
    excitationSection(s, h),
    initialEstimateSection(s, h),
    // The drone's parameter changes, the forecasts, the intent-change alarm and the intent
    // change (reference.switch) (extras.js).
    ...extraSections(s, h),
    ...caseSections(s, h),
    jsonSection(root, s, h),
  );
  syncEditor(root, s, { force: true });
}

/**
 * The helpers every section is built with (extras.js's too), for the scenario `s` (a copy of
 * the one shown) in `root`: `el`; `number(path, label, opts)`, `vector(path, labels, opts)`
 * and `checkbox(path, label, opts)`, fields that edit `path`; `section(title, open,
 * ...children)`, a collapsible section that stays open across re-renders; `help(text)`;
 * `edit(mutate, meta)`, an edit of a copy of the scenario in effect handed to `onChange`;
 * `uid()`, the next control id's number; `THETA` and `COORD`, the parameters' and the
 * coordinates' names; `ctx` and `onChange` as given.
 */
function controlKit(root, s, onChange, ctx) {
  const wasOpen = new Set([...root.querySelectorAll('details[open] > summary')].map((e) => e.textContent));
  const fresh = root.childElementCount === 0;
  const uid = () => ctx.nextControlId++;
  const edit = (mutate, meta = {}) => {
    const next = structuredClone(ctx.scenario ?? s);
    mutate(next);
    onChange(next, meta);
  };

  // `scenario`: where the shown value is read (default: the scenario); `fill`: a field the
  // normalized scenario leaves out at its defaults (extras.js), filled in before the edit.
  const number = (path, label, { step = 'any', title, full = label, scenario: view = s, fill } = {}) => {
    const id = `c${uid()}`;
    // type=text keeps what was typed on screen (a number input empties letters and 1e309).
    const input = el('input', { id, type: 'text', 'data-path': path, 'data-label': full, title, inputmode: 'decimal', autocomplete: 'off', spellcheck: 'false' });
    if (full !== label) input.setAttribute('aria-label', full);
    const v = getPath(view, path);
    input.value = v === null || v === undefined ? '' : String(v);
    input.addEventListener('change', () => {
      const t = input.value.trim();
      const n = t === '' ? NaN : Number(t);
      if (!Number.isFinite(n)) onChange(null, { path, label: full, text: t });
      else edit((o) => { fillDefaults(o, fill); setPath(o, path, n); }, { path, label: full });
    });
    return el('div', { class: 'field' }, el('label', { for: id, text: label }), input);
  };

  const vector = (path, labels, opts = {}) => {
    const box = el('div', { class: 'vector' });
    labels.forEach((l, i) => box.appendChild(number(`${path}[${i}]`, l, { ...opts, full: `${opts.prefix ?? ''}${l}` })));
    return box;
  };

  const checkbox = (path, label, { scenario: view = s, fill, then } = {}) => {
    const id = `c${uid()}`;
    const input = el('input', { id, type: 'checkbox', 'data-path': path, 'data-label': label });
    input.checked = !!getPath(view, path);
    input.addEventListener('change', () => edit((o) => {
      fillDefaults(o, fill);
      setPath(o, path, input.checked);
      then?.(o, input.checked);
    }, { path, label }));
    return el('div', { class: 'field check' }, input, el('label', { for: id, text: label }));
  };

  const section = (title, open, ...children) => {
    const d = el('details', { class: 'section' }, el('summary', { text: title }), ...children);
    d.open = fresh ? open : wasOpen.has(title);
    return d;
  };

  const help = (text) => el('p', { class: 'help', text });
  const THETA = ctx.labels.theta.map((t) => `${t.symbol} ${t.name}`);
  const COORD = ctx.labels.coords.map((c) => c.name);
  return { el, number, vector, checkbox, section, help, edit, onChange, uid, ctx, THETA, COORD };
}

/** A `<select>` of `options` (`[value, text]`) with its label, for the field `path`. */
function choice(h, path, label, options, value) {
  const id = `c${h.uid()}`;
  const select = el('select', { id, 'data-path': path }, ...options.map(([v, text]) => el('option', { value: v, text })));
  select.value = value;
  return { select, field: el('div', { class: 'field' }, el('label', { for: id, text: label }), select) };
}

function runSection({ number, section, help }) {
  return section('Run', true,
    number('seed', 'Noise seed', { step: '1' }),
    number('horizon', 'Horizon (s)'),
    number('dt', 'Step dt (s)'),
    number('metrics_start', 'Metrics from t ≥ (s)'),
    help('Changing a control re-runs the scenario to the horizon: a case’s own control re-runs only that case.'),
  );
}

/** The yaw reference ψᵈ: constant or a sine, and its numbers. */
function yawSection(s, h) {
  const { number, section, help, edit } = h;
  const box = el('div');
  const isSine = s.reference.yaw && typeof s.reference.yaw === 'object' && 'sine' in s.reference.yaw;
  const { select, field } = choice(h, 'reference.yaw', 'ψᵈ', [['constant', 'constant'], ['sine', 'sine']], isSine ? 'sine' : 'constant');
  select.addEventListener('change', () => edit((o) => {
    o.reference.yaw = select.value === 'sine'
      ? { sine: { amplitude: 0.5, period: 10, phase: 0, offset: 0 } }
      : { constant: 0 };
  }, { structural: true }));
  box.appendChild(field);
  if (isSine) {
    for (const [k, l] of [['amplitude', 'amplitude (rad)'], ['period', 'period (s)'], ['phase', 'phase (rad)'], ['offset', 'offset (rad)']]) {
      box.appendChild(number(`reference.yaw.sine.${k}`, l, { full: `ψᵈ sine ${l}` }));
    }
  } else {
    box.appendChild(number('reference.yaw.constant', 'value (rad)', { full: 'ψᵈ constant (rad)' }));
  }
  return section('Yaw reference ψᵈ', false, box,
    help('With ψᵈ = 0 and no yaw excitation, θ5…θ8 have no effect on the outputs.'));
}

function noiseSection({ vector, section, help, COORD }) {
  return section('Measurement noise', false,
    help('Mean absolute value per coordinate (Gaussian, σ = mean·√(π/2)).'),
    el('h3', { text: 'on q (m, rad)' }),
    vector('noise.position_mean_abs', COORD, { prefix: 'noise on q: ' }),
    el('h3', { text: 'on q̇ (m/s, rad/s), Case 1 only' }),
    vector('noise.velocity_mean_abs', COORD, { prefix: 'noise on q̇: ' }),
  );
}

/** The excitation η: per channel its list of sines, each removable, and a button to add one. */
function excitationSection(s, { number, section, edit }) {
  const ex = el('div');
  for (const [key, name] of CHANNELS) {
    const list = s.excitation[key] || [];
    const table = el('div', { class: 'sines' });
    table.appendChild(el('h3', { text: `η on ${name}: Σ a·sin(ω t + φ)` }));
    list.forEach((_, i) => {
      const row = el('div', { class: 'sine-row' },
        number(`excitation.${key}[${i}].amplitude`, 'a', { full: `η on ${name}, sine ${i + 1}: amplitude a` }),
        number(`excitation.${key}[${i}].frequency`, 'ω (rad/s)', { full: `η on ${name}, sine ${i + 1}: ω (rad/s)` }),
        number(`excitation.${key}[${i}].phase`, 'φ (rad)', { full: `η on ${name}, sine ${i + 1}: φ (rad)` }));
      const rm = el('button', { type: 'button', class: 'small', title: `Remove this sine from ${name}`, text: '✕' });
      rm.setAttribute('aria-label', `Remove sine ${i + 1} of ${name}`);
      rm.addEventListener('click', () => edit((o) => o.excitation[key].splice(i, 1), { structural: true }));
      row.appendChild(rm);
      table.appendChild(row);
    });
    const add = el('button', { type: 'button', class: 'small', text: `+ sine on ${name}` });
    add.addEventListener('click', () => edit((o) => (o.excitation[key] ||= []).push({ amplitude: 1, frequency: 2, phase: 0 }), { structural: true }));
    table.appendChild(add);
    ex.appendChild(table);
  }
  return section('Excitation η', false, ex);
}

/** What a new Θ̂(0) of each kind starts from. */
const INITIAL_ESTIMATES = {
  values: { values: [0.9, 0.09, 35, 35, 17.6, -0.5, 0.5, 0, 4.9] },
  // A guess of the drone (the paper's drone 20 % heavier, 30 % more inertia).
  physical: { physical: { mass: 0.672, drag: 0.12, ixx: 0.0185, iyy: 0.0185, izz: 0.0369, g: 9.81 } },
  scale: { scale: 0.5 },
};

/** The initial estimate Θ̂(0): a scale of the true Θ, its values, or a prior of the drone. */
function initialEstimateSection(s, h) {
  const { number, vector, section, edit, THETA } = h;
  const ie = el('div');
  const kind = ['values', 'physical'].find((k) => s.initial_estimate && k in s.initial_estimate) ?? 'scale';
  const { select, field } = choice(h, 'initial_estimate', 'Θ̂(0)', [['scale', 'scale × true Θ (the paper’s: 0.5)'], ['values', 'values'], ['physical', 'prior (physical)']], kind);
  select.addEventListener('change', () => edit((o) => {
    o.initial_estimate = structuredClone(INITIAL_ESTIMATES[select.value]);
  }, { structural: true }));
  ie.appendChild(field);
  if (kind === 'values') {
    ie.appendChild(vector('initial_estimate.values', THETA, { prefix: 'Θ̂(0) ' }));
  } else if (kind === 'physical') {
    for (const [k, l] of [['mass', 'mass (kg)'], ['drag', 'drag A (kg/s)'], ['ixx', 'Ixx (kg m²)'], ['iyy', 'Iyy (kg m²)'], ['izz', 'Izz (kg m²)'], ['g', 'g (m/s²)']]) {
      ie.appendChild(number(`initial_estimate.physical.${k}`, l, { full: `prior ${l}` }));
    }
  } else {
    ie.appendChild(number('initial_estimate.scale', 'scale', { full: 'Θ̂(0) scale × the true Θ (0.5: the paper’s choice)' }));
  }
  return section('Initial estimate Θ̂(0)', false, ie);
}

/**
 * One section per case of the scenario: enabled, then each numeric vector of the case's
 * settings (9 = per parameter, 6 = per coordinate) and each number; the update law and
 * anything else is edited as JSON.
 */
function caseSections(s, { number, vector, checkbox, section, help, ctx, THETA, COORD }) {
  const out = [];
  for (const info of ctx.infos) {
    const cfg = s.cases[info.key];
    if (!cfg) continue;
    const path = `cases.${info.key}`;
    const parts = [checkbox(`${path}.enabled`, `run Case ${info.number}`), help(`Measures ${info.measures}; ${info.summary}.`)];
    for (const [field, value] of Object.entries(cfg)) {
      const names = Array.isArray(value) && value.length === THETA.length ? THETA
        : Array.isArray(value) && value.length === COORD.length ? COORD : null;
      const head = CASE_FIELDS[field] ?? field;
      if (names) parts.push(el('h3', { text: head }), vector(`${path}.${field}`, names, { prefix: `Case ${info.number} ${head.split(' (')[0].split(',')[0]} ` }));
      else if (typeof value === 'number') parts.push(number(`${path}.${field}`, head, { full: `Case ${info.number} ${head}` }));
    }
    if ('law' in cfg) parts.push(help(`Update-law options beyond the paper (projection, annealing, staged start, …) are edited in “Scenario JSON” under ${path}.law.`));
    out.push(section(`Case ${info.number}: ${info.name}`, false, ...parts));
  }
  return out;
}

/**
 * The whole scenario as JSON: Apply merges only the fields edited there into the scenario in
 * effect (`applyEdits`), Revert shows the scenario in effect again.
 */
function jsonSection(root, s, { section, onChange, uid, ctx }) {
  const taId = `c${uid()}`;
  const ta = el('textarea', { id: taId, rows: '24', spellcheck: 'false', 'data-path': '', wrap: 'off' });
  const note = el('span', { class: 'help editor-note', id: `${taId}-note`, 'aria-live': 'polite' });
  ta.setAttribute('aria-describedby', note.id);
  ta.addEventListener('input', () => {
    ta.dataset.dirty = '1';
    note.textContent = 'Edited: Apply to run it (only the fields you change here are applied).';
  });
  const apply = el('button', { type: 'button', id: 'btn-apply-json', text: 'Apply JSON' });
  apply.addEventListener('click', () => {
    let v;
    try {
      v = JSON.parse(ta.value);
    } catch (e) {
      onChange(null, { error: `The JSON does not parse: ${e.message}`, editor: true });
      return;
    }
    onChange(applyEdits(JSON.parse(ta.dataset.base), v, ctx.scenario ?? s), { structural: true, editor: true });
  });
  const revert = el('button', { type: 'button', id: 'btn-revert-json', text: 'Revert' });
  revert.addEventListener('click', () => syncEditor(root, ctx.scenario ?? s, { force: true }));
  return section('Scenario JSON', false,
    el('label', { for: taId, text: 'Full scenario (same format as cloe run --config); the controls and this editor show the same scenario' }),
    ta, el('div', { class: 'editor-bar' }, apply, revert, note));
}

/**
 * A copy of `spec` with every number to 4 significant digits, as one would describe a drone
 * (the paper's 1/θ1 = 0.5600044800358402 kg is its 0.56 kg drone).
 */
const rounded = (spec) => JSON.parse(JSON.stringify(spec), (k, v) => (typeof v === 'number' ? Number(v.toPrecision(4)) : v));

/** The physical quantities of a drone (`Physical` in the core), with their units. */
const PHYSICAL = [
  ['mass', 'mass m (kg)'],
  ['drag', 'drag A (kg/s)'],
  ['ixx', 'Ixx (kg·m²)'],
  ['iyy', 'Iyy (kg·m²)'],
  ['izz', 'Izz (kg·m²)'],
  ['g', 'g (m/s²)'],
];

/**
 * “Your drone”: the true drone (`plant.physical`) and the prior (`initial_estimate.physical`)
 * as physical quantities, each field validated by the core like every control; buttons to
 * describe a Θ-given drone physically, to start from a prior, or from the `robust` preset
 * (from `ctx.presets`, the core's presets).
 */
function droneSection(s, { number, checkbox, section, help, edit, ctx }) {
  const robust = JSON.parse(ctx.presets?.find((p) => p.id === 'robust')?.json ?? 'null');
  const parts = [help('The simulated drone (the truth) and your guess of it (the prior). The estimators only ever see the prior: Θ̂(0) is the prior, and with “adapt to the prior” on (prior_adapted) the excitation amplitudes, the step dt and the projection boxes are derived from the prior, never from the true drone.')];
  const actions = el('div', { class: 'drone-actions' });
  if (robust) {
    const b = el('button', { type: 'button', class: 'small', id: 'btn-robust', text: 'Start from the robust preset', title: 'The paper’s drone with a prior 20–40 % off, the three CLOE cases with the Gauss–Newton law, adapted to the prior: then replace only the drone and the prior.' });
    b.addEventListener('click', () => edit((o) => { for (const k of Object.keys(o)) delete o[k]; Object.assign(o, structuredClone(robust)); }, { structural: true }));
    actions.appendChild(b);
  }
  // One row per quantity: its name, the truth, the prior (a column that is not physical
  // holds its explanation and a button instead).
  const grid = el('div', { class: 'drone-grid', role: 'group', 'aria-label': 'True drone and prior' });
  const place = (node, col, row, rows = 1) => {
    node.style.gridColumn = String(col);
    node.style.gridRow = rows > 1 ? `${row} / span ${rows}` : String(row);
    grid.appendChild(node);
  };
  const columns = [
    ['True drone (simulated)', 'plant', s.plant, robust && {
      text: 'Given as Θ (θ1…θ9), edited in “Scenario JSON” under plant.theta.',
      button: 'Describe it physically',
      title: 'Replaces Θ by the paper’s drone as mass, drag, inertias and g (the robust preset’s drone), editable here.',
      apply: (o) => { o.plant = rounded(robust.plant); },
    }],
    ['Prior (what the estimators see)', 'initial_estimate', s.initial_estimate, robust && {
      text: `No prior: Θ̂(0) is ${'scale' in (s.initial_estimate ?? {}) ? `${s.initial_estimate.scale} × the true Θ${s.initial_estimate.scale === 0.5 ? ', the paper’s choice, built from the truth' : ', built from the truth'}` : 'given as values'} (initial_estimate).`,
      button: 'Start from a prior',
      title: 'The robust preset’s prior (the paper’s drone off by 20–40 % on each quantity), with the scenario adapted to it.',
      apply: (o) => { o.initial_estimate = rounded(robust.initial_estimate); o.prior_adapted = true; },
    }],
  ];
  PHYSICAL.forEach(([, l], r) => place(el('span', { class: 'drone-qty', text: l }), 1, r + 2));
  columns.forEach(([title, base, spec, convert], c) => {
    place(el('h3', { text: title }), c + 2, 1);
    if (spec && typeof spec === 'object' && 'physical' in spec) {
      PHYSICAL.forEach(([k, l], r) => place(el('div', { class: 'drone-cell' }, number(`${base}.physical.${k}`, l, { full: `${title}: ${l}` })), c + 2, r + 2));
    } else if (convert) {
      const b = el('button', { type: 'button', class: 'small', text: convert.button, title: convert.title });
      b.addEventListener('click', () => edit(convert.apply, { structural: true }));
      place(el('div', { class: 'drone-cell' }, help(convert.text), b), c + 2, 2, PHYSICAL.length);
    }
  });
  parts.push(actions, grid);
  if (s.initial_estimate && typeof s.initial_estimate === 'object' && 'physical' in s.initial_estimate) {
    parts.push(checkbox('prior_adapted', 'Adapt excitation, dt and projection boxes to the prior (prior_adapted)'));
  }
  return section('Your drone: the truth and the prior', true, ...parts);
}

/**
 * Shows `scenario` in the JSON editor of `root`, unless it holds edits not yet applied
 * (then it keeps them and says so; `force` overwrites them).
 * @param {HTMLElement} root
 * @param {object} scenario
 * @param {{ force?: boolean }} [opts]
 */
export function syncEditor(root, scenario, { force = false } = {}) {
  const ta = root.querySelector('textarea[data-path=""]');
  if (!ta) return;
  const note = root.querySelector('.editor-note');
  if (ta.dataset.dirty === '1' && !force) {
    note.textContent = 'The controls changed the scenario; your unapplied edits here are kept and Apply merges only them. Revert shows the scenario in effect.';
    return;
  }
  ta.value = formatJson(scenario);
  ta.dataset.base = JSON.stringify(scenario);
  ta.dataset.dirty = '0';
  note.textContent = '';
}

/**
 * Shows one message per field next to its control: `errors` maps a control's data-path to
 * its message; those controls (and `extra`, the core's field of an editor error) are marked
 * invalid, every other mark and message is cleared.
 * @param {HTMLElement} root
 * @param {Record<string, string>} errors
 * @param {string | null} [extra]
 */
export function showFieldErrors(root, errors, extra = null) {
  for (const e of root.querySelectorAll('.field-error')) e.remove();
  markInvalid(root, null);
  for (const [path, message] of Object.entries(errors)) {
    const input = [...root.querySelectorAll('[data-path]')].find((e) => e.getAttribute('data-path') === path);
    if (!input) continue;
    mark(input);
    const p = el('p', { class: 'field-error', id: `${input.id}-error`, text: message });
    input.setAttribute('aria-describedby', p.id);
    (input.closest('.field') ?? input).after(p);
  }
  if (extra !== null) markInvalid(root, extra, true);
}

function mark(e) {
  e.setAttribute('aria-invalid', 'true');
  e.closest('details')?.setAttribute('open', '');
}

/** Marks the control whose data-path is `field` (and clears the others unless `keep`). */
export function markInvalid(root, field, keep = false) {
  if (!keep) for (const e of root.querySelectorAll('[aria-invalid]')) e.removeAttribute('aria-invalid');
  if (!field) return;
  for (const e of root.querySelectorAll('[data-path]')) if (e.getAttribute('data-path') === field) mark(e);
}
