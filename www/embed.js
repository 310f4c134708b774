// The page's panels as the URL asks (`?embed=1&plots=…`, url.js): only the chosen panels
// show; in an embed two panels sit side by side (style.css) and three or more get tabs, one
// panel at a time, so that each fits the frame (800×600 and up).
import * as views from './views.js';

/** Shows the panels of `state.view.plots` and lays out an embed (`state.view.embed`). */
export function layoutPanels(state) {
  const { embed, plots } = state.view;
  if (embed) document.body.classList.add('embed');
  for (const sec of document.querySelectorAll('[data-plot]')) sec.hidden = !plots.includes(sec.dataset.plot);
  if (embed) embedTabs(state);
}

/** An embed of three or more panels: a tab per panel, the first shown. */
function embedTabs(state) {
  const panels = state.view.plots.map((p) => document.querySelector(`[data-plot="${p}"]`)).filter(Boolean);
  // Two panels sit side by side (style.css); three or more get tabs.
  if (panels.length === 2) document.body.classList.add('embed-two');
  if (panels.length < 3) return;
  const bar = document.createElement('div');
  bar.id = 'embed-tabs';
  bar.setAttribute('role', 'tablist');
  const show = (i) => {
    panels.forEach((p, j) => { p.hidden = j !== i; });
    for (const [j, b] of [...bar.children].entries()) b.setAttribute('aria-selected', String(j === i));
    views.resizeAll(state);
    views.drawAll(state);
  };
  panels.forEach((p, i) => {
    const b = document.createElement('button');
    b.type = 'button';
    b.setAttribute('role', 'tab');
    b.dataset.tab = p.dataset.plot;
    b.textContent = p.querySelector('h2')?.firstChild?.textContent.trim() ?? p.dataset.plot;
    b.addEventListener('click', () => show(i));
    bar.appendChild(b);
  });
  document.getElementById('key').before(bar);
  panels.forEach((p, j) => { p.hidden = j !== 0; });
  bar.firstChild.setAttribute('aria-selected', 'true');
}
