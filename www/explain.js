// The "What you are looking at" strip: the paper, one line per case (from the core's
// caseInfo()), one sentence per preset, why some parameters stay flat, and how to read the
// excitation table. Text only (textContent), no markup from anywhere.

/** The paper every "Fig.", "Table", "Lemma", "Theorem" and equation number refers to. */
export const PAPER = 'Closed-Loop Output Error Approaches for Drone\u2019s Physics Informed Trajectory Inference';

/** What to look at, per case key; a case the page does not know gets the generic hint. */
const LOOK = {
  physics: 'θ̂1, θ̂3, θ̂4, θ̂9 reach the dashed truth within seconds, and ‖E‖ stays under Theorem 1\u2019s bound μ1.',
  admittance: 'θ̂1, θ̂2, θ̂9 creep toward the truth; θ̂3…θ̂7 stay flat (see below).',
  nested: 'like Case 2, a little faster on θ̂1, θ̂9; θ̂3…θ̂7 stay flat (see below).',
};
const LOOK_ANY = 'each θ̂ₖ against its dashed truth, and ‖w − q‖.';

/**
 * One sentence per preset id of the core (`presetNames()`); a preset without one gets none.
 * @param {string} id
 * @returns {string | null}
 */
export function presetSentence(id) {
  const one = /^(nine-)?case(\d+)$/.exec(id);
  if (id === 'paper') return 'Paper: all three — the paper\u2019s simulation (Table I gains, ψᵈ = 0, no yaw excitation, 100 s), Cases 1, 2, 3 side by side.';
  if (id === 'nine') return 'All nine: all three — beyond the paper, a 200 s flight with a yaw sine and excitation on every channel, tuned so that Case 1 identifies all nine parameters.';
  if (one && !one[1]) return `Paper: Case ${one[2]} — the paper\u2019s simulation with Case ${one[2]} only.`;
  if (one) return `All nine: Case ${one[2]} — the all-nine flight with Case ${one[2]} only.`;
  if (id === 'compare') return 'Compare: the paper\u2019s flight and its three cases beside two extended Kalman filters on x = [q, q̇, Θ] (Case 4 measures q and q̇ like Case 1, Case 5 q only like Cases 2/3): same drone, noise and information.';
  if (id === 'compare-nine') return 'Compare: the all-nine flight and its three cases beside the two Kalman filters (Cases 4 and 5).';
  if (id === 'compare-robust') return 'Compare: the robust preset (the three cases with the Gauss–Newton law, a prior instead of the answer) beside the two Kalman filters (Cases 4 and 5).';
  if (id === 'payload') return 'Payload: all three (Gauss–Newton) — the drone drops 30 % of its mass (and inertia) at t = 60 s; the estimators are not told. The θ̂ plots draw the changing truth; compare the robust law with the paper\u2019s (scenario JSON “law”).';
  if (id === 'intent') return 'Intent change: all three — at t = 60 s the drone leaves the circle for a hover while the models keep the circle; the cases\u2019 output errors grow; the intent-change alarm that detects it is listed in the alarm table under the tables.';
  if (id === 'robust') return 'Robust: all three (Gauss–Newton) — identifying all nine parameters of a drone from a prior guess (the flight turns in yaw), no gain to tune: replace the drone and the prior (“Your drone” in the controls), keep the rest.';
  return null;
}

function el(tag, text, cls) {
  const e = document.createElement(tag);
  if (text) e.textContent = text;
  if (cls) e.className = cls;
  return e;
}

/**
 * Fills `root` with the strip for the cases `infos` (caseInfo) and the presets `presets`
 * (`[{ id }]`).
 * @param {HTMLElement} root
 * @param {object[]} infos
 * @param {{ id: string }[]} presets
 */
export function renderExplain(root, infos, presets) {
  const box = el('div', '', 'explain-body');
  const paper = el('p');
  paper.append('Every figure, table, lemma, theorem and equation number on this page refers to the paper ');
  paper.append(el('cite', `“${PAPER}”`));
  paper.append(': a model of the drone with estimated parameters Θ̂ runs beside the measurements, its output w is steered toward them, and Θ̂ learns from the output error e (closed-loop output error, CLOE).');
  box.appendChild(paper);
  // The book sits at docs/ beside the page in the hosted site (scripts/build-site.sh).
  const book = el('p');
  const link = (href, text) => Object.assign(document.createElement('a'), { href, textContent: text });
  book.append('The documentation explains ', link('docs/cases.html', 'the three cases with their equations'), ', the presets and every measured result: ', link('docs/', 'the book'), '.');
  box.appendChild(book);
  const cases = el('ul', '', 'explain-cases');
  for (const i of infos) {
    const li = el('li');
    li.appendChild(el('strong', `Case ${i.number} (${i.label}, ${i.name}):`));
    li.append(` measures ${i.measures}; ${i.summary}. Look at: ${LOOK[i.key] ?? LOOK_ANY}`);
    cases.appendChild(li);
  }
  box.appendChild(cases);
  // One sentence per preset: the families here, each button's own as its tooltip.
  const families = ['paper', 'nine'].filter((id) => presets.some((p) => p.id === id)).map((id) => presetSentence(id).replace(/^[^—]*— /, ''));
  if (families.length) box.appendChild(el('p', `Presets: “Paper” is ${families[0]}${families[1] ? ` “All nine” is ${families[1]}` : ''} “Case N” runs that case alone; hover a preset for its sentence.`, 'explain-presets'));
  box.appendChild(el('p', 'Why θ̂3…θ̂7 stay flat in Cases 2/3: with ψᵈ = 0 and no yaw excitation, yaw stays 0 and the regressor columns of θ5…θ8 vanish (in every case); the filters scale θ3, θ4\u2019s torque columns by ≈ 1/(λ1λ2) (Case 2) or 1/λ² (Case 3) and the model\u2019s attitude loop absorbs the error, so they get under one e-fold per window.'));
  box.appendChild(el('p', 'Excitation table (the paper\u2019s Lemma 1): an e-fold is a shrinking of a parameter\u2019s error by the factor e ≈ 2.7; the table gives how many a decoupled gradient law could make in the last window, Γₖ·Sₖₖ·(1 − R²ₖ), with 1 − R²ₖ (how independent that regressor column is of the others) in brackets. ✓ = at least 1 e-fold per window (excited); without ✓ an estimate is not identified, however small its error.'));
  box.appendChild(el('p', 'Cramér–Rao column of Table II (computed after each run): the smallest 1-σ error any unbiased estimator could reach from this run\u2019s measurements, and each estimate\u2019s error in units of it (|Θ̃|/σ near 1: as good as the data allow; “not identifiable”: the run says nothing about that parameter). “Your drone” (controls) holds the true drone and your prior of it; the drone-family panel flies the scenario on random drones from their priors only, as cloe family does.'));
  root.replaceChildren(box);
}
