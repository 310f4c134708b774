// The scenario controls. Every input carries `data-path`, the same field path the core's
// validation errors name (e.g. `cases.admittance.lambda2[2]`), so an error can be shown at
// its control. Values are never interpreted here: the core validates every change.

// The per-case sections are built from the core's caseInfo() and the case's own fields in
// the scenario, so a case added to the core gets its controls with no edit here.
const CHANNELS = [
  ['force', 'F'],
  ['tau_phi', 'τφ'],
  ['tau_theta', 'τθ'],
  ['tau_psi', 'τψ'],
];

let uid = 0;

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

function setPath(obj, path, value) {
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
};

/**
 * Renders the controls for `scenario` into `root`. `onChange(next, { structural })` is
 * called with a modified deep copy after every committed edit. `infos` (caseInfo) and
 * `labels` (θ and coordinate names) come from the core.
 */
export function renderControls(root, scenario, onChange, { infos, labels }) {
  const THETA = labels.theta.map((t) => `${t.symbol} ${t.name}`);
  const COORD = labels.coords.map((c) => c.name);
  const s = structuredClone(scenario);
  root.replaceChildren();
  const commit = (structural = false) => onChange(structuredClone(s), { structural });

  const number = (path, label, { step = 'any', title } = {}) => {
    const id = `c${uid++}`;
    const input = el('input', { id, type: 'number', step, 'data-path': path, title, inputmode: 'decimal' });
    const v = getPath(s, path);
    input.value = v === null || v === undefined ? '' : String(v);
    input.addEventListener('change', () => {
      const t = input.value.trim();
      const n = t === '' ? NaN : Number(t);
      // A non-number is passed on as null: the core names the field in its error.
      setPath(s, path, Number.isFinite(n) ? n : null);
      commit();
    });
    return el('div', { class: 'field' }, el('label', { for: id, text: label }), input);
  };

  const vector = (path, labels, opts) => {
    const box = el('div', { class: 'vector' });
    labels.forEach((l, i) => box.appendChild(number(`${path}[${i}]`, l, opts)));
    return box;
  };

  const checkbox = (path, label) => {
    const id = `c${uid++}`;
    const input = el('input', { id, type: 'checkbox', 'data-path': path });
    input.checked = !!getPath(s, path);
    input.addEventListener('change', () => {
      setPath(s, path, input.checked);
      commit();
    });
    return el('div', { class: 'field check' }, input, el('label', { for: id, text: label }));
  };

  const section = (title, open, ...children) => {
    const d = el('details', { class: 'section' }, el('summary', { text: title }), ...children);
    d.open = open;
    return d;
  };

  const help = (text) => el('p', { class: 'help', text });

  // Run.
  root.appendChild(
    section('Run', true,
      number('seed', 'Noise seed', { step: '1' }),
      number('horizon', 'Horizon (s)'),
      number('dt', 'Step dt (s)'),
      number('metrics_start', 'Metrics from t ≥ (s)'),
      help('Changing a control re-runs the scenario to the horizon: a case’s own control re-runs only that case.'),
    ),
  );

  // Yaw reference.
  const yawBox = el('div');
  const yawId = `c${uid++}`;
  const yawSel = el('select', { id: yawId, 'data-path': 'reference.yaw' },
    el('option', { value: 'constant', text: 'constant' }),
    el('option', { value: 'sine', text: 'sine' }));
  const isSine = s.reference.yaw && typeof s.reference.yaw === 'object' && 'sine' in s.reference.yaw;
  yawSel.value = isSine ? 'sine' : 'constant';
  yawSel.addEventListener('change', () => {
    s.reference.yaw = yawSel.value === 'sine'
      ? { sine: { amplitude: 0.5, period: 10, phase: 0, offset: 0 } }
      : { constant: 0 };
    commit(true);
  });
  yawBox.appendChild(el('div', { class: 'field' }, el('label', { for: yawId, text: 'ψᵈ' }), yawSel));
  if (isSine) {
    for (const [k, l] of [['amplitude', 'amplitude (rad)'], ['period', 'period (s)'], ['phase', 'phase (rad)'], ['offset', 'offset (rad)']]) {
      yawBox.appendChild(number(`reference.yaw.sine.${k}`, l));
    }
  } else {
    yawBox.appendChild(number('reference.yaw.constant', 'value (rad)'));
  }
  root.appendChild(section('Yaw reference ψᵈ', false, yawBox,
    help('With ψᵈ = 0 and no yaw excitation, θ5…θ8 have no effect on the outputs.')));

  // Noise.
  root.appendChild(
    section('Measurement noise', false,
      help('Mean absolute value per coordinate (Gaussian, σ = mean·√(π/2)).'),
      el('h4', { text: 'on q (m, rad)' }),
      vector('noise.position_mean_abs', COORD),
      el('h4', { text: 'on q̇ (m/s, rad/s), Case 1 only' }),
      vector('noise.velocity_mean_abs', COORD),
    ),
  );

  // Excitation.
  const ex = el('div');
  for (const [key, name] of CHANNELS) {
    const list = s.excitation[key] || [];
    const table = el('div', { class: 'sines' });
    table.appendChild(el('h4', { text: `η on ${name}: Σ a·sin(ω t + φ)` }));
    list.forEach((_, i) => {
      const row = el('div', { class: 'sine-row' },
        number(`excitation.${key}[${i}].amplitude`, 'a'),
        number(`excitation.${key}[${i}].frequency`, 'ω (rad/s)'),
        number(`excitation.${key}[${i}].phase`, 'φ (rad)'));
      const rm = el('button', { type: 'button', class: 'small', title: `Remove this sine from ${name}`, text: '✕' });
      rm.setAttribute('aria-label', `Remove sine ${i + 1} of ${name}`);
      rm.addEventListener('click', () => {
        s.excitation[key].splice(i, 1);
        commit(true);
      });
      row.appendChild(rm);
      table.appendChild(row);
    });
    const add = el('button', { type: 'button', class: 'small', text: `+ sine on ${name}` });
    add.addEventListener('click', () => {
      (s.excitation[key] ||= []).push({ amplitude: 1, frequency: 2, phase: 0 });
      commit(true);
    });
    table.appendChild(add);
    ex.appendChild(table);
  }
  root.appendChild(section('Excitation η', false, ex));

  // Initial estimate.
  const ie = el('div');
  const ieId = `c${uid++}`;
  const ieSel = el('select', { id: ieId, 'data-path': 'initial_estimate' },
    el('option', { value: 'scale', text: 'scale × Θ' }),
    el('option', { value: 'values', text: 'values' }));
  const ieValues = s.initial_estimate && 'values' in s.initial_estimate;
  ieSel.value = ieValues ? 'values' : 'scale';
  ieSel.addEventListener('change', () => {
    s.initial_estimate = ieSel.value === 'values'
      ? { values: [0.9, 0.09, 35, 35, 17.6, -0.5, 0.5, 0, 4.9] }
      : { scale: 0.5 };
    commit(true);
  });
  ie.appendChild(el('div', { class: 'field' }, el('label', { for: ieId, text: 'Θ̂(0)' }), ieSel));
  ie.appendChild(ieValues ? vector('initial_estimate.values', THETA) : number('initial_estimate.scale', 'scale'));
  root.appendChild(section('Initial estimate Θ̂(0)', false, ie));

  // Cases: enabled, then each numeric vector of the case's settings (9 = per parameter,
  // 6 = per coordinate); the update law and anything else is edited as JSON.
  for (const info of infos) {
    const cfg = s.cases[info.key];
    if (!cfg) continue;
    const path = `cases.${info.key}`;
    const parts = [checkbox(`${path}.enabled`, `run Case ${info.number}`), help(`Measures ${info.measures}; ${info.summary}.`)];
    for (const [field, value] of Object.entries(cfg)) {
      const names = Array.isArray(value) && value.length === THETA.length ? THETA
        : Array.isArray(value) && value.length === COORD.length ? COORD : null;
      if (names) parts.push(el('h4', { text: CASE_FIELDS[field] ?? field }), vector(`${path}.${field}`, names));
      else if (typeof value === 'number') parts.push(number(`${path}.${field}`, CASE_FIELDS[field] ?? field));
    }
    if ('law' in cfg) parts.push(help(`Update-law options beyond the paper (projection, annealing, staged start, …) are edited in “Scenario JSON” under ${path}.law.`));
    root.appendChild(section(`Case ${info.number}: ${info.name}`, false, ...parts));
  }

  // Whole scenario as JSON.
  const taId = `c${uid++}`;
  const ta = el('textarea', { id: taId, rows: '12', spellcheck: 'false', 'data-path': '' });
  ta.value = JSON.stringify(s, null, 1);
  const apply = el('button', { type: 'button', text: 'Apply JSON' });
  apply.addEventListener('click', () => {
    let v;
    try {
      v = JSON.parse(ta.value);
    } catch (e) {
      onChange(null, { error: `The JSON does not parse: ${e.message}` });
      return;
    }
    onChange(v, { structural: true });
  });
  root.appendChild(section('Scenario JSON', false, el('label', { for: taId, text: 'Full scenario (same format as cloe run --config)' }), ta, apply));
}

/** Marks the control whose data-path is `field` (and clears the others). */
export function markInvalid(root, field) {
  for (const e of root.querySelectorAll('[aria-invalid]')) e.removeAttribute('aria-invalid');
  if (!field) return;
  for (const e of root.querySelectorAll('[data-path]')) {
    if (e.getAttribute('data-path') === field) {
      e.setAttribute('aria-invalid', 'true');
      e.closest('details')?.setAttribute('open', '');
    }
  }
}
