// Live Tables II and III beside the paper's values, and the noise attenuation figures.
// Built with textContent only. Every figure is the core's (its report, its sweep and family
// statistics, its Cramér–Rao bound); only the paper's own |Θ̃| % in brackets is computed here (the core gives
// the paper's Θ̂, not its error).
import { fmt } from './plots.js';

/** Row labels of the parameters, "θ1 1/m", from the core's labels(). */
export const thetaNames = (labels) => labels.theta.map((t) => `${t.symbol} ${t.name}`);

function cell(tag, text, cls) {
  const c = document.createElement(tag);
  c.textContent = text;
  if (cls) c.className = cls;
  return c;
}

function row(cells) {
  const tr = document.createElement('tr');
  for (const c of cells) tr.appendChild(c);
  return tr;
}

function pct(truth, est) {
  const d = Math.abs(est - truth);
  return truth !== 0 ? (100 * d) / Math.abs(truth) : 100 * d;
}

/** A header cell: a string, or `{ text, title }` (the title is its tooltip). */
function headCell(h) {
  if (typeof h === 'string') return cell('th', h);
  const c = cell('th', h.text);
  c.title = h.title;
  return c;
}

function table(caption, head, rows) {
  const t = document.createElement('table');
  t.appendChild(cell('caption', caption));
  const thead = document.createElement('thead');
  thead.appendChild(row(head.map(headCell)));
  t.appendChild(thead);
  const tb = document.createElement('tbody');
  for (const r of rows) tb.appendChild(row(r));
  t.appendChild(tb);
  // Wide tables scroll inside their own box on narrow screens.
  const wrap = document.createElement('div');
  wrap.className = 'table-wrap';
  wrap.tabIndex = 0;
  wrap.setAttribute('role', 'region');
  wrap.setAttribute('aria-label', caption);
  wrap.appendChild(t);
  return wrap;
}

/** What the Cramér–Rao column means, in one sentence (its header's tooltip and the table's note). */
export const BOUND_MEANING = 'Cramér–Rao bound σₖ: the smallest 1-σ error any unbiased estimator could reach from this run’s measurements (each case its own sensors: q and q̇ for Case 1, q for Cases 2/3), in % like |Θ̃|; then, in parentheses, the estimate’s error in units of it, |Θ̃ₖ|/σₖ (● within 3σ, ◐ within 30σ, ○ beyond).';

/** What the family's bound columns mean (their headers' tooltip). */
const FAMILY_BOUND_MEANING = 'Cramér–Rao bound σₖ of each run for the case’s sensors (1 σ, % like |Θ̃|), its median over the runs where θₖ is identifiable; and the estimate’s error in units of it, |Θ̃ₖ|/σₖ, median and worst (● within 3σ, ◐ within 30σ, ○ beyond), as cloe family --crlb.';

/** Significant digits for a bound or an efficiency (they span many decades). */
function sig(v) {
  if (v === 0) return '0';
  const a = Math.abs(v);
  return a >= 1e5 || a < 1e-3 ? v.toExponential(1) : a >= 100 ? v.toFixed(0) : v.toPrecision(2);
}

/**
 * The bound cell of case `c`, parameter `k`, from `bound` (state.bound, see bound.js) if it
 * belongs to `report`.
 */
function boundCell(bound, report, c, k) {
  if (!report.done) return cell('td', '—', 'muted');
  if (!bound || bound.report !== report) return cell('td', '…', 'muted');
  if (bound.status === 'computing') return cell('td', 'computing…', 'muted');
  if (bound.status !== 'done') return cell('td', 'n/a', 'muted');
  const col = bound.columns[c.case];
  if (col?.held?.[k]) return cell('td', 'held (user’s choice)', 'muted');
  const s = col?.crlb_pct[k];
  if (s === null || s === undefined) return cell('td', 'not identifiable', 'poor');
  // A diverged estimate has no meaningful error in units of the bound.
  if (c.diverged) return cell('td', `${sig(s)} (diverged)`, 'poor');
  const e = col.efficiency[k];
  return cell('td', `${sig(s)} (${sig(e)}σ)`, e <= 3 ? 'good' : e <= 30 ? 'fair' : 'poor');
}

/**
 * The line under the tables (`p`, #bound-status): what the bound is and its state in words,
 * with `data-bound-ms` once computed. Outside #tables, so that the tables' text is the same
 * for the same run however long the bound took.
 */
export function renderBoundNote(p, report, bound) {
  let status;
  if (!report.done) status = 'The bound is computed once a run reaches its horizon (Run to end).';
  else if (!bound || bound.report !== report || bound.status === 'computing') status = `Computing the bound in a Web Worker (18 extra flights of the drone)… ${Math.floor(100 * (bound?.report === report ? bound.progress ?? 0 : 0))} %`;
  else if (bound.status === 'done') status = bound.reused ? `Bound kept from the previous run (same drone and noise; ${(bound.ms / 1000).toFixed(2)} s for the efficiencies).` : `Bound computed in ${(bound.ms / 1000).toFixed(1)} s in a Web Worker (18 extra flights of the drone).`;
  else status = `No bound: ${bound.message}.`;
  p.textContent = `Table II, CR σ — ${BOUND_MEANING} ${status}`;
  if (bound?.report === report && bound.status === 'done') p.dataset.boundMs = String(bound.ms);
  else delete p.dataset.boundMs;
}

/**
 * Renders the report (from the core) into `root`. `state` gives `infos` (caseInfo: the
 * paper's figures per case, null for a case the paper lacks), `labels`, `paper`
 * (`paperTables()`, for the paper's Θ) and `isPaper` (show the paper's values in brackets).
 */
export function renderTables(root, report, { infos, labels, paper, isPaper, bound }) {
  const cases = report.cases;
  const THETA = thetaNames(labels);
  const COORD = labels.coords.map((c) => c.name);
  const UNITS = labels.coords.map((c) => c.unit);
  const figures = (c) => (isPaper ? infos.find((i) => i.number === c.case)?.paper ?? null : null);
  const bracket = (c, v) => (figures(c) ? ` [${v}]` : '');
  const shown = [
    table2(report, { THETA, paper, isPaper, bound, figures, bracket, infos }),
    disturbanceTable(cases),
    table3(cases, { COORD, UNITS, isPaper, figures, bracket }),
    truthTable(report, COORD, UNITS),
    adequacyTable(cases, COORD),
    trackingTable(cases, THETA),
    forecastTable(cases),
    alarmTable(cases),
    excitationTable(cases, THETA),
  ];
  root.replaceChildren(...shown.filter(Boolean));
}

/** The SI unit of each θₖ (Θ's order: 1/m, A/m, 1/Ixx, 1/Iyy, 1/Izz, three inertia ratios, g). */
export const THETA_UNITS = ['1/kg', '1/s', '1/(kg·m²)', '1/(kg·m²)', '1/(kg·m²)', '1 (ratio)', '1 (ratio)', '1 (ratio)', 'm/s²'];

/** A cell of `text` with the paper's figure `paper` (' [v]', or '') under it. */
function withPaper(text, paper, cls) {
  const c = cell('td', text, cls);
  if (paper) c.appendChild(cell('span', paper, 'paper'));
  return c;
}

/** A diverged case's words: "diverged at t = T s" (the core's divergence time), or ''. */
export const divergedAt = (c, digits = 3) => (c.diverged ? `diverged at t = ${c.divergence.time.toFixed(digits)} s` : '');

/** A stated σ of θ̂ in % as |Θ̃| (100·σ where the truth is 0); "held" where the case holds θ. */
function statedCell(sd, truth, held) {
  if (held || sd === 0) return cell('td', 'held', 'muted');
  return cell('td', sig((100 * sd) / (truth === 0 ? 1 : Math.abs(truth))));
}

/**
 * Table II, one block per case (the blocks wrap to the width, so that no case needs
 * sideways scrolling): per parameter its unit, the truth, θ̂, |Θ̃| % (the paper's in
 * brackets) and the Cramér–Rao column. `figures(c)`: the paper's figures of case `c` when
 * shown, `bracket(c, v)`: `v` in brackets when they are.
 */
function table2(report, { THETA, paper, isPaper, bound, figures, bracket, infos }) {
  const cases = report.cases;
  const blocks = cases.map((c) => {
    // A diverged case was stopped: its estimates are those at its divergence, said in its header.
    const at = c.diverged ? ` at t = ${c.divergence.time.toFixed(3)} s (diverged)` : '';
    const head = ['k', 'true', `Case ${c.case} θ̂${at}`, '|Θ̃| %', { text: 'CR σ % (|Θ̃|/σ)', title: BOUND_MEANING }];
    // The σ the case's own law states for θ̂ (√diag of its covariance), where it has one.
    const sd = c.theta_sd ?? null;
    if (sd) head.push({ text: 'stated σ %', title: 'the 1-σ the case’s law states for θ̂: √diag of its covariance (Gauss–Newton P, the EKF’s Θ block), in % as |Θ̃|' });
    const rows = THETA.map((name, k) => {
      const truth = c.theta_true[k] ?? paper.theta_true[k];
      const th = cell('th', truth === 0 ? `${name} ¹` : name);
      th.appendChild(cell('small', ` ${THETA_UNITS[k] ?? ''}`, 'unit'));
      const p = figures(c)?.table2[k];
      const e = c.theta_err_pct[k];
      return [th, cell('td', fmt(truth)),
        withPaper(fmt(c.theta_hat[k]), bracket(c, p === undefined ? '' : fmt(p)), c.diverged ? 'poor' : undefined),
        withPaper(e.toFixed(2), bracket(c, p === undefined ? '' : pct(paper.theta_true[k], p).toFixed(2)), e < 1 ? 'good' : e < 10 ? 'fair' : 'poor'),
        boundCell(bound, report, c, k),
        ...(sd ? [statedCell(sd[k], truth, c.held?.[k])] : [])];
    });
    const name = infos.find((i) => i.number === c.case)?.name ?? '';
    const status = c.diverged ? ` — ${divergedAt(c)}: its estimates there, not final` : '';
    const block = table(`Case ${c.case} ${name}${status}`, head, rows);
    if (c.diverged) block.classList.add('diverged');
    return block;
  });
  const box = document.createElement('div');
  box.id = 'table2';
  const stopped = cases.some((c) => c.diverged) ? ' (a diverged case: at its divergence)' : '';
  const title = cell('p', `Table II: estimates at t = ${report.time.toFixed(2)} s${stopped}; |Θ̃| % = 100·|θ̂ − θ|/|θ|${isPaper ? ' (paper in brackets)' : ''}; CR σ: the Cramér–Rao bound. Units per row; ¹ a zero truth: % = 100 × |θ̂ − θ|.${report.theta0 ? ` Θ̂(0) = ${report.theta0}.` : ''}`, 'table2-title');
  box.append(title, ...blocks);
  return box;
}

/**
 * The nuisance parameters a case estimated beside Θ̂ — a horizontal disturbance
 * (`gauss_newton.disturbance`, a Kalman comparator's `disturbance`), the motors' lag
 * (`motor_lag`) and the sensors' latency (`gauss_newton.latency`) — with the σ its estimator
 * states, or null when no case estimates any.
 */
function disturbanceTable(cases) {
  const with_ = cases.filter((c) => c.disturbance || c.motor_lag || c.latency);
  if (!with_.length) return null;
  const head = ['', ...with_.map((c) => `Case ${c.case}`)];
  const value = (v, sd) => `${fmt(v)} ± ${sig(sd)}`;
  const rows = [];
  if (with_.some((c) => c.disturbance)) {
    for (const [k, n] of ['d_x', 'd_y'].entries()) {
      rows.push([cell('th', `${n} (m/s²)`), ...with_.map((c) => cell('td', c.disturbance ? value(c.disturbance.value[k], c.disturbance.sd[k]) : '—'))]);
    }
  }
  if (with_.some((c) => c.motor_lag)) {
    rows.push([cell('th', 'τ (ms)'), ...with_.map((c) => cell('td', c.motor_lag ? value(1e3 * c.motor_lag.value, 1e3 * c.motor_lag.sd) : '—'))]);
  }
  if (with_.some((c) => c.latency)) {
    rows.push([cell('th', 'δ (ms)'), ...with_.map((c) => cell('td', c.latency ? value(1e3 * c.latency.value, 1e3 * c.latency.sd) : '—'))]);
  }
  return table('Estimated beside Θ̂: a constant disturbance d̂ (a mean wind’s θ2·w), the motors’ lag τ̂, the sensors’ latency δ̂ — each ± the σ its estimator states', head, rows);
}

/** Table III: per coordinate each case's mean |q measured − w| (the paper's in brackets). */
function table3(cases, { COORD, UNITS, isPaper, figures, bracket }) {
  const head = ['ē', ...cases.map((c) => (c.diverged ? `Case ${c.case} (${divergedAt(c)})` : `Case ${c.case}`))];
  const rows = COORD.map((n, i) => [
    cell('th', `e${i + 1} ${n} (${UNITS[i]})`),
    ...cases.map((c) => cell('td', c.mean_abs_error[i].toFixed(4) + bracket(c, figures(c)?.table3[i].toFixed(4)))),
  ]);
  return table(`Table III: mean |q measured − w| in m (x, y, z) and rad (φ, θ, ψ)${isPaper ? ' (paper in brackets)' : ''}`, head, rows);
}

/**
 * Against the true state: per coordinate the noise's RMS and each case's RMS(w − q true) with
 * its ratio to the noise, over the whole run, then over the second half (the core's samples
 * at t ≥ horizon/2: past the initial transient; '–' until the run gets there or for a case
 * stopped before it).
 */
function truthTable(report, COORD, UNITS) {
  const cases = report.cases;
  const half = report.horizon / 2;
  const ratioCell = (rms, a) => cell('td', `${rms.toFixed(4)} (${a == null ? 'n/a' : a.toFixed(3)})`, a == null ? '' : a < 1 ? 'good' : 'poor');
  const head = ['RMS(w − q true)', 'noise RMS', ...cases.map((c) => `Case ${c.case} (ratio${c.diverged ? `; ${divergedAt(c)}` : ''})`),
    ...cases.map((c) => ({ text: `Case ${c.case}, t ≥ ${+half.toFixed(2)} s`, title: 'The same over the second half of the run (t ≥ horizon/2), past the initial transient' }))];
  const rows = COORD.map((n, i) => [
    cell('th', `${n} (${UNITS[i]})`),
    cell('td', (cases[0]?.rms_noise[i] ?? 0).toFixed(4)),
    ...cases.map((c) => ratioCell(c.rms_error_vs_truth[i], c.noise_attenuation[i])),
    ...cases.map((c) => (c.samples_late > 0 ? ratioCell(c.rms_error_vs_truth_late[i], c.noise_attenuation_late[i]) : cell('td', '–'))),
  ]);
  return table('Against the true state: RMS in m (x, y, z) and rad (φ, θ, ψ); ratio (dimensionless) < 1: the model beats the sensors', head, rows);
}

/**
 * Whether each case's model explains the data (the core's `diagnostics`, once the run is
 * done): per coordinate the output error's RMS/σ (assumed noise) and its Ljung–Box Q, or null
 * before any verdict.
 */
function adequacyTable(cases, COORD) {
  const judged = cases.filter((c) => c.diagnostics);
  if (!judged.length) return null;
  const head = ['', ...judged.map((c) => ({ text: `Case ${c.case}: ${c.diagnostics.adequate ? '● adequate' : '○ not adequate'}`, title: c.diagnostics.summary }))];
  const rows = COORD.map((n, i) => [
    cell('th', n),
    ...judged.map((c) => {
      const d = c.diagnostics.coordinates[i];
      return cell('td', `${d.level.toFixed(2)} / ${d.ljung_box.toFixed(0)}${d.adequate ? '' : ' ○'}`, d.adequate ? 'good' : 'poor');
    }),
  ]);
  const t0 = judged[0].diagnostics.window[0];
  return table(`Model adequacy: the output error y − w at t ≥ ${+t0.toFixed(2)} s, RMS/σ of the assumed noise (dimensionless, adequate ≤ 1.2) / Ljung–Box Q over 20 lags (χ²(20) if white, adequate ≤ 45.3)`, head, rows);
}

/** The persistent excitation (the paper's Lemma 1) of the cases that report it, or null. */
function excitationTable(cases, THETA) {
  const ex = cases.filter((c) => c.excitation);
  if (!ex.length) return null;
  const head = ['θ', ...ex.map((c) => `Case ${c.case}: e-folds (indep.)`)];
  const rows = THETA.map((name, k) => [
    cell('th', name),
    ...ex.map((c) => {
      const e = c.excitation;
      const eff = e.gain_efolds[k] * e.independent[k];
      return cell('td', `${eff >= 1e-3 && eff < 1e4 ? eff.toFixed(3) : eff.toExponential(1)} (${e.independent[k].toFixed(2)})${e.excited[k] ? ' ✓' : ''}`, e.excited[k] ? 'good' : 'poor');
    }),
  ]);
  rows.push([cell('th', 'cond(Sₙ)'), ...ex.map((c) => cell('td', c.excitation.condition == null ? '∞' : c.excitation.condition.toExponential(2)))]);
  return table(`Persistent excitation (the paper’s Lemma 1), window ending at t = ${ex[0].excitation.t_end.toFixed(0)} s: e-folds Γₖ·Sₖₖ·(1 − R²ₖ) per window (dimensionless), (1 − R²ₖ) in brackets, ✓ = excited (≥ 1 e-fold)`, head, rows);
}

/** The forecasts' scores (scenario `forecast`) per case and horizon, or null without forecasts. */
function forecastTable(cases) {
  const fc = cases.filter((c) => c.forecast);
  if (!fc.length) return null;
  const m = (v) => (v == null ? '–' : v.toFixed(4));
  return table('Forecasts: RMS of the position error ‖p̂ − p‖ (m) of each case’s forecast, of the same inferred state rolled forward with the true Θ, and of the constant-velocity extrapolation q_meas + H·q̇_meas',
    ['case', 'horizon (s)', 'forecast', 'true Θ', 'constant velocity', 'scored', 'diverged'],
    fc.flatMap((c) => c.forecast.map((h) => [cell('th', `Case ${c.case}`), cell('td', String(h.horizon_s)),
      cell('td', m(h.rms_position_m), h.rms_position_m != null && h.rms_position_true_theta_m != null && h.rms_position_m <= 2 * h.rms_position_true_theta_m ? 'good' : 'fair'),
      cell('td', m(h.rms_position_true_theta_m)), cell('td', m(h.rms_position_constant_velocity_m)),
      cell('td', String(h.forecasts)), cell('td', String(h.diverged))])));
}

/** The intent-change alarms (scenario `alarm`) per case, or null without the alarm. */
function alarmTable(cases) {
  const al = cases.filter((c) => c.alarm);
  if (!al.length) return null;
  return table('Intent-change alarm (scenario “alarm”): alarms on each case’s output error; times in s, the monitored time in h',
    ['case', 'alarms', 'switch at (s)', 'detection delay (s)', 'false alarms', 'monitored (h)', 'estimates held from (s)'],
    al.map((c) => [cell('th', `Case ${c.case}`), cell('td', String(c.alarm.times.length)),
      cell('td', c.alarm.switch_at == null ? '–' : String(c.alarm.switch_at)),
      cell('td', c.alarm.detection_delay_s == null ? '–' : c.alarm.detection_delay_s.toFixed(3)),
      cell('td', String(c.alarm.false_alarms), c.alarm.false_alarms ? 'poor' : 'good'), cell('td', c.alarm.monitored_h.toFixed(3)),
      cell('td', c.estimates_held_at == null ? '–' : c.estimates_held_at.toFixed(3))]));
}

/** The recovery band of the core's tracking (`RECOVERY_BAND_PCT` in src/tracking.rs). */
const RECOVERY_BAND_PCT = 5;

/**
 * The tracking of the drone's parameter changes (`plant.events`; each case's `tracking`, see
 * core.js `reportOf`): one row per event, case and changed parameter, or null without events.
 * `THETA`: the parameters' row names.
 */
function trackingTable(cases, THETA) {
  const tc = cases.filter((c) => c.tracking?.length);
  if (!tc.length) return null;
  const rows = [];
  const n = tc[0].tracking.length;
  for (let e = 0; e < n; e++) {
    for (const c of tc) {
      const ev = c.tracking[e];
      const span = ev.start === ev.end ? `Event ${ev.event + 1}: step at ${ev.start} s` : `Event ${ev.event + 1}: ramp ${ev.start}–${ev.end} s`;
      for (const p of ev.params) {
        const rec = p.recovery_s;
        rows.push([cell('th', span), cell('th', `Case ${c.case}`), cell('td', THETA[p.theta - 1] ?? `θ${p.theta}`),
          cell('td', `${fmt(p.truth_before)} → ${fmt(p.truth_after)}`),
          cell('td', rec == null ? 'not recovered' : rec.toFixed(2), rec == null ? 'poor' : rec <= 10 ? 'good' : 'fair'),
          cell('td', p.peak_error_pct.toFixed(2)), cell('td', p.integrated_error_pct_s.toFixed(2))]);
      }
    }
  }
  if (!rows.length) return null;
  return table(`Tracking of the drone’s parameter changes (plant.events): per event, case and changed parameter, the time from the event’s end until θ̂ is back within ${RECOVERY_BAND_PCT} % of the new truth and stays there (to the next event or the end of the run), the peak error and the error integrated over that window; times in s, errors in % of the truth`,
    ['event', 'case', 'θ', 'truth before → after', 'recovery (s)', 'peak error %', '∫ error (%·s)'], rows);
}

/**
 * The core's statistics of a sweep (`SweepRunner.stats()`, as `cloe sweep --json`:
 * `{ seeds, cases: [{ case, seeds, diverged_seeds, theta_err_pct: [{ mean, sd, min, max,
 * worst_seed }] }] }`), or nothing for `null`. Only formatting here.
 */
export function renderSweep(root, stats, labels, divergences = {}) {
  if (!stats || !stats.seeds.length) {
    root.replaceChildren();
    return;
  }
  const THETA = thetaNames(labels);
  const tables = stats.cases.map((c) => {
    const allDiverged = c.diverged_seeds.length === c.seeds;
    const rows = THETA.map((name, k) => {
      if (allDiverged) return [cell('th', name), cell('td', 'all diverged'), cell('td', ''), cell('td', '')];
      if (c.held?.[k]) return [cell('th', name), cell('td', 'held (user’s choice)', 'muted'), cell('td', ''), cell('td', '')];
      const st = c.theta_err_pct[k];
      return [cell('th', name), cell('td', `${st.mean.toFixed(2)} ± ${st.sd.toFixed(2)}`, st.mean < 1 ? 'good' : st.mean < 10 ? 'fair' : 'poor'),
        cell('td', st.max.toFixed(2)), cell('td', String(st.worst_seed))];
    });
    // Each diverged seed with the time it diverged (`divergences[case][seed]`, from its report).
    const when = (seed) => (divergences[c.case]?.[seed] == null ? `seed ${seed}` : `seed ${seed} diverged at t = ${divergences[c.case][seed].toFixed(3)} s`);
    const diverged = c.diverged_seeds.length ? ` (${c.diverged_seeds.map(when).join('; ')}; left out)` : '';
    return table(`Case ${c.case}: |Θ̃ₖ| % over ${c.seeds} seeds${diverged}`, ['θ', 'mean ± sd', 'worst', 'seed'], rows);
  });
  root.replaceChildren(...tables);
}

/**
 * The core's statistics of a drone family (`FamilyRunner.stats()`, as `cloe family --json`:
 * `{ members: [{ index, drone, prior }], seeds, cases: [{ case, runs, diverged: [[drone,
 * seed]], theta_err_pct: [{ median, worst, worst_run: [drone, seed] }], and with the bound
 * (`--crlb`) crlb_pct and efficiency in the same form }], peak_roll_pitch_deg,
 * drone_diverged }`), or nothing for `null`. Only formatting here.
 * `infos`: caseInfo (case names).
 */
export function renderFamily(root, stats, labels, infos) {
  if (!stats || !stats.cases.length) {
    root.replaceChildren();
    return;
  }
  const THETA = thetaNames(labels);
  const run = (r) => `drone ${r[0]}, seed ${r[1]}`;
  const tables = stats.cases.map((c) => {
    const info = infos.find((i) => i.number === c.case);
    // With the bound (`cloe family --crlb`): the median σ %, the median, mean and worst |Θ̃|/σ
    // (an efficient estimator: 0.674, 0.798), and for a case with a prior covariance the
    // posterior bound's median σ % (finite also where the flight does not excite θ).
    const withBound = !!c.crlb_pct;
    const withPosterior = withBound && !!c.posterior_pct;
    const nBound = 4 + (withPosterior ? 1 : 0);
    const blank = (n) => Array.from({ length: n }, () => cell('td', ''));
    const posteriorCell = (k) => (withPosterior ? [cell('td', c.posterior_pct[k].median === null ? '–' : sig(c.posterior_pct[k].median))] : []);
    const boundCells = (k) => {
      if (!withBound) return [];
      if (c.held?.[k]) return [cell('td', 'held (user’s choice)', 'muted'), ...blank(nBound - 1)];
      const s = c.crlb_pct[k];
      const e = c.efficiency[k];
      if (s.median === null) return [cell('td', 'not identifiable', 'poor'), ...blank(3), ...posteriorCell(k)];
      const grade = (v) => (v <= 3 ? 'good' : v <= 30 ? 'fair' : 'poor');
      const eff = (v) => (v === null || v === undefined ? cell('td', '–') : cell('td', `${sig(v)}σ`, grade(v)));
      return [cell('td', sig(s.median)), eff(e.median), eff(e.mean), eff(e.worst), ...posteriorCell(k)];
    };
    const rows = THETA.map((name, k) => {
      const st = c.theta_err_pct[k];
      if (st.median === null) return [cell('th', name), cell('td', 'all diverged'), cell('td', ''), cell('td', ''), ...(withBound ? blank(nBound) : [])];
      return [cell('th', name), cell('td', st.median.toFixed(2), st.median < 1 ? 'good' : st.median < 10 ? 'fair' : 'poor'),
        cell('td', st.worst.toFixed(2), st.worst < 1 ? 'good' : st.worst < 10 ? 'fair' : 'poor'), cell('td', run(st.worst_run)), ...boundCells(k)];
    });
    const at = (r, i) => (c.diverged_at?.[i] == null ? run(r) : `${run(r)} diverged at t = ${c.diverged_at[i].toFixed(3)} s`);
    const div = c.diverged.length ? `; diverged ${c.diverged.length} (${c.diverged.map(at).join('; ')}), left out` : '; none diverged';
    const head = ['θ', 'median', 'worst', 'worst run'];
    if (withBound) {
      head.push({ text: 'bound σ % median', title: FAMILY_BOUND_MEANING }, { text: '|Θ̃|/σ median', title: FAMILY_BOUND_MEANING },
        { text: 'mean', title: 'Mean |Θ̃|/σ over the runs; an efficient unbiased estimator: 0.798 (median 0.674)' }, { text: '|Θ̃|/σ worst', title: FAMILY_BOUND_MEANING });
      if (withPosterior) head.push({ text: 'posterior σ % median', title: 'The posterior (van Trees) bound (F + P(0)⁻¹)⁻¹ with the case’s prior: finite also where the flight does not excite θ (there about the prior’s σ)' });
    }
    return table(`Case ${c.case} ${info?.name ?? ''}: |Θ̃ₖ| % over ${c.runs} runs${div}`, head, rows);
  });
  // The inferred trajectory against the truth over each run's second half (t ≥ horizon/2, past
  // the initial transient): RMS(w − q_true)/RMS(y − q_true) per coordinate, median / worst over
  // the runs that did not diverge (< 1: closer to the truth than the sensors).
  const COORDS = ['x', 'y', 'z', 'φ', 'θ', 'ψ'];
  const ratio = (v) => (v === null || v === undefined ? '–' : v >= 100 ? v.toFixed(0) : v.toPrecision(2));
  const late = table(
    'Inferred trajectory against the truth, second half of each run (t ≥ horizon/2): RMS(w − q_true)/RMS(y − q_true), median / worst',
    ['case', ...COORDS],
    stats.cases.map((c) => [cell('th', `Case ${c.case}`),
      ...COORDS.map((_, i) => {
        const st = c.noise_attenuation_late?.[i];
        if (!st || st.median === null) return cell('td', '–', 'muted');
        return cell('td', `${ratio(st.median)} / ${ratio(st.worst)}`, st.worst < 1 ? 'good' : st.worst < 3 ? 'fair' : 'poor');
      })]),
  );
  late.id = 'family-late';
  const q = (v) => (v >= 100 ? v.toFixed(0) : v.toPrecision(3));
  const members = table(
    'The drones: true (prior)',
    ['drone', 'mass kg', 'drag kg/s', 'Ixx kg·m²', 'Iyy kg·m²', 'Izz kg·m²', 'g m/s²'],
    stats.members.map((m) => [cell('th', String(m.index)),
      ...['mass', 'drag', 'ixx', 'iyy', 'izz'].map((f) => cell('td', `${q(m.drone[f])} (${q(m.prior[f])})`)),
      cell('td', `${m.drone.g.toFixed(3)} (${m.prior.g.toFixed(3)})`)]),
  );
  const summary = document.createElement('p');
  summary.id = 'family-summary';
  summary.className = 'help';
  const plant = stats.drone_diverged.length ? ` The simulated drone itself diverged in ${stats.drone_diverged.map(run).join('; ')}.` : '';
  const world = stats.members.some((m) => m.reality) ? ' Each drone flew in a world of its own, not the model’s (wind and gusts, quadratic drag, motor lag, sensor bias, the controller on its measurements; each drone’s in the JSON of cloe family --reality).' : '';
  summary.textContent = `Largest roll/pitch of any drone that did not diverge: ${stats.peak_roll_pitch_deg.toFixed(1)}°.${plant}${world}`;
  root.replaceChildren(summary, ...tables, late, members);
}

export { table as makeTable, cell as makeCell };
