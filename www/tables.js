// Live Tables II and III beside the paper's values, and the noise attenuation figures.
// Built with textContent only. Every figure is the core's (its report, its sweep
// statistics); only the paper's own |Θ̃| % in brackets is computed here (the core gives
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

function table(caption, head, rows) {
  const t = document.createElement('table');
  t.appendChild(cell('caption', caption));
  const thead = document.createElement('thead');
  thead.appendChild(row(head.map((h) => cell('th', h))));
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

/**
 * Renders the report (from the core) into `root`. `state` gives `infos` (caseInfo: the
 * paper's figures per case, null for a case the paper lacks), `labels`, `paper`
 * (`paperTables()`, for the paper's Θ) and `isPaper` (show the paper's values in brackets).
 */
export function renderTables(root, report, { infos, labels, paper, isPaper }) {
  const cases = report.cases;
  const THETA = thetaNames(labels);
  const COORD = labels.coords.map((c) => c.name);
  const figures = (c) => (isPaper ? infos.find((i) => i.number === c.case)?.paper ?? null : null);
  const bracket = (c, v) => (figures(c) ? ` [${v}]` : '');
  const head2 = ['k', 'true'];
  for (const c of cases) head2.push(`Case ${c.case} θ̂`, '|Θ̃| %');
  const rows2 = THETA.map((name, k) => {
    const truth = cases[0]?.theta_true[k] ?? paper.theta_true[k];
    // A zero truth has no relative error: the core gives 100 × the absolute error (like the paper).
    const r = [cell('th', truth === 0 ? `${name} (% = 100 × |θ̂ − θ|)` : name), cell('td', fmt(truth))];
    for (const c of cases) {
      const p = figures(c)?.table2[k];
      r.push(cell('td', fmt(c.theta_hat[k]) + bracket(c, p === undefined ? '' : fmt(p))));
      const e = c.theta_err_pct[k];
      r.push(cell('td', e.toFixed(2) + bracket(c, p === undefined ? '' : pct(paper.theta_true[k], p).toFixed(2)), e < 1 ? 'good' : e < 10 ? 'fair' : 'poor'));
    }
    return r;
  });
  const head3 = ['ē', ...cases.map((c) => `Case ${c.case}`)];
  const rows3 = COORD.map((n, i) => [
    cell('th', `e${i + 1} ${n}`),
    ...cases.map((c) => cell('td', c.mean_abs_error[i].toFixed(4) + bracket(c, figures(c)?.table3[i].toFixed(4)))),
  ]);
  const headA = ['RMS(w − q true)', 'noise RMS', ...cases.map((c) => `Case ${c.case} (ratio)`)];
  const rowsA = COORD.map((n, i) => [
    cell('th', n),
    cell('td', (cases[0]?.rms_noise[i] ?? 0).toFixed(4)),
    ...cases.map((c) => {
      const a = c.noise_attenuation[i];
      return cell('td', `${c.rms_error_vs_truth[i].toFixed(4)} (${a == null ? 'n/a' : a.toFixed(3)})`, a == null ? '' : a < 1 ? 'good' : 'poor');
    }),
  ]);
  const ex = cases.filter((c) => c.excitation);
  const headE = ['θ', ...ex.map((c) => `Case ${c.case}: e-folds (indep.)`)];
  const rowsE = THETA.map((name, k) => [
    cell('th', name),
    ...ex.map((c) => {
      const e = c.excitation;
      const eff = e.gain_efolds[k] * e.independent[k];
      return cell('td', `${eff >= 1e-3 && eff < 1e4 ? eff.toFixed(3) : eff.toExponential(1)} (${e.independent[k].toFixed(2)})${e.excited[k] ? ' ✓' : ''}`, e.excited[k] ? 'good' : 'poor');
    }),
  ]);
  if (ex.length) {
    rowsE.push([cell('th', 'cond(Sₙ)'), ...ex.map((c) => cell('td', c.excitation.condition == null ? '∞' : c.excitation.condition.toExponential(2)))]);
  }
  const exTable = ex.length
    ? table(`Persistent excitation (the paper’s Lemma 1), window ending at t = ${ex[0].excitation.t_end.toFixed(0)} s: e-folds Γₖ·Sₖₖ·(1 − R²ₖ) per window, (1 − R²ₖ) in brackets, ✓ = excited (≥ 1 e-fold)`, headE, rowsE)
    : null;
  root.replaceChildren(
    table(`Table II: estimates at t = ${report.time.toFixed(2)} s; |Θ̃| % = 100·|θ̂ − θ|/|θ|${isPaper ? ' (paper in brackets)' : ''}`, head2, rows2),
    table(`Table III: mean |q measured − w|${isPaper ? ' (paper in brackets)' : ''}`, head3, rows3),
    table('Against the true state; ratio < 1: the model beats the sensors', headA, rowsA),
    ...(exTable ? [exTable] : []),
  );
}

/**
 * The core's statistics of a sweep (`SweepRunner.stats()`, as `cloe sweep --json`:
 * `{ seeds, cases: [{ case, seeds, diverged_seeds, theta_err_pct: [{ mean, sd, min, max,
 * worst_seed }] }] }`), or nothing for `null`. Only formatting here.
 */
export function renderSweep(root, stats, labels) {
  if (!stats || !stats.seeds.length) {
    root.replaceChildren();
    return;
  }
  const THETA = thetaNames(labels);
  const tables = stats.cases.map((c) => {
    const allDiverged = c.diverged_seeds.length === c.seeds;
    const rows = THETA.map((name, k) => {
      if (allDiverged) return [cell('th', name), cell('td', 'all diverged'), cell('td', ''), cell('td', '')];
      const st = c.theta_err_pct[k];
      return [cell('th', name), cell('td', `${st.mean.toFixed(2)} ± ${st.sd.toFixed(2)}`, st.mean < 1 ? 'good' : st.mean < 10 ? 'fair' : 'poor'),
        cell('td', st.max.toFixed(2)), cell('td', String(st.worst_seed))];
    });
    const diverged = c.diverged_seeds.length ? ` (diverged: ${c.diverged_seeds.join(', ')})` : '';
    return table(`Case ${c.case}: |Θ̃ₖ| % over ${c.seeds} seeds${diverged}`, ['θ', 'mean ± sd', 'worst', 'seed'], rows);
  });
  root.replaceChildren(...tables);
}
