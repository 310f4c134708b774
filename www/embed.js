// The page's panels as the URL asks (`?embed=1&plots=…`, url.js): only the chosen panels
// show. An embed is laid out for its frame, whatever the frame's size: two chart panels sit
// side by side in a frame at least 700 px wide, otherwise (and for three or more, or a panel
// of tables) there is a tab per panel, one panel at a time; every panel then fits the frame's
// height (`fitEmbed`): the charts take the height left, the tables shrink to fit.
import * as views from './views.js';

/** Panels of tables: never side by side, shrunk (CSS zoom) to fit the frame when needed. */
const TABLES = ['tables', 'sweep', 'family'];

/** Narrowest frame (px) in which two chart panels sit side by side. */
const TWO_UP = 700;

/**
 * Shows the panels of `state.view.plots` and lays out an embed (`state.view.embed`): `tab`
 * is the panel shown first (one of the plots; default the first), `controls` false hides
 * the play bar.
 */
export function layoutPanels(state, { tab = null, controls = true } = {}) {
  const { embed, plots } = state.view;
  if (embed) document.body.classList.add('embed');
  if (embed && !controls) document.body.classList.add('embed-bare');
  for (const sec of document.querySelectorAll('[data-plot]')) sec.hidden = !plots.includes(sec.dataset.plot);
  if (embed) embedTabs(state, tab);
}

/** The panels of an embed: side by side, or a tab per panel with `first` shown. */
function embedTabs(state, first) {
  const panels = state.view.plots.map((p) => document.querySelector(`[data-plot="${p}"]`)).filter(Boolean);
  const twoUp = panels.length === 2 && window.innerWidth >= TWO_UP && !panels.some((p) => TABLES.includes(p.dataset.plot));
  if (twoUp) document.body.classList.add('embed-two');
  if (panels.length < 2 || twoUp) return;
  const bar = document.createElement('div');
  bar.id = 'embed-tabs';
  bar.setAttribute('role', 'tablist');
  const show = (i) => {
    panels.forEach((p, j) => { p.hidden = j !== i; });
    for (const [j, b] of [...bar.children].entries()) b.setAttribute('aria-selected', String(j === i));
    if (!state.plots) return;
    views.renderKey(state);
    views.resizeAll(state);
    views.drawAll(state);
    fitEmbed(state);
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
  show(Math.max(0, panels.findIndex((p) => p.dataset.plot === first)));
}

/** Bottom margin kept free under a panel (its padding and border, and a hair), px. */
const BOTTOM = 12;

/**
 * Fits each panel on display into the frame's height: the charts of a grid share the height
 * left below the grid's top (row by row), the 3-D path takes what is left under it, and a
 * panel of tables is zoomed out until it fits (never in). Called after every layout change
 * of an embed (`views.resizeAll`); `chartsToo` false fits the tables only. Done within the
 * caller's task (microtasks only).
 * @param {object} state
 */
export async function fitEmbed(state, { chartsToo = true } = {}) {
  if (!state.view.embed || !state.plots) return;
  if (chartsToo) await fitCharts(state);
  tableTabs(state);
  for (const name of TABLES) zoomToFit(document.querySelector(`[data-plot="${name}"]`));
}

/**
 * The tables panel of an embed shows one table at a time, chosen in a row of small tabs
 * above it (Table II C1, Table II C2, …, Table III, …): all of them side by side would be
 * zoomed out past reading in a small frame. Table II's blocks, one per case, are a tab each.
 * The choice (by name) is kept in `state.view.table` across redraws of the tables.
 */
function tableTabs(state) {
  const root = document.getElementById('tables');
  const pages = tablePages(root);
  let bar = document.getElementById('table-tabs');
  if (pages.length < 2) {
    bar?.remove();
    return;
  }
  const names = pages.map((p) => p.name);
  const chosen = pages[Math.max(0, names.indexOf(state.view.table))];
  if (!bar || bar.dataset.names !== names.join('|')) {
    bar?.remove();
    bar = document.createElement('div');
    bar.id = 'table-tabs';
    bar.setAttribute('role', 'tablist');
    bar.setAttribute('aria-label', 'Tables');
    bar.dataset.names = names.join('|');
    names.forEach((name) => {
      const b = document.createElement('button');
      b.type = 'button';
      b.setAttribute('role', 'tab');
      b.dataset.table = name;
      b.textContent = name;
      b.addEventListener('click', () => {
        state.view.table = name;
        tableTabs(state);
        zoomToFit(root.closest('[data-plot]'));
      });
      bar.appendChild(b);
    });
    root.before(bar);
  }
  for (const p of pages) {
    p.el.hidden = p.el !== chosen.el;
    if (p.part) p.part.hidden = p.part !== chosen.part;
  }
  for (const b of bar.children) b.setAttribute('aria-selected', String(b.dataset.table === chosen.name));
}

/**
 * The tables as tabs: `{ el, part, name }` per table (`el` a child of `root`), Table II's
 * per-case blocks (`part`, inside `el`) one each.
 */
function tablePages(root) {
  const pages = [];
  for (const el of root.children) {
    const blocks = el.id === 'table2' ? [...el.querySelectorAll(':scope > .table-wrap')] : [];
    if (blocks.length > 1) {
      for (const part of blocks) pages.push({ el, part, name: `Table II ${tableName(part).replace(/^Case (\d+).*/, 'C$1')}` });
    } else {
      pages.push({ el, part: null, name: tableName(el) });
    }
  }
  return pages;
}

/** A table's short name: its caption up to the first colon, semicolon or parenthesis ("Table II"). */
function tableName(el) {
  const caption = el.getAttribute('aria-label') ?? el.querySelector(':scope > p, caption, h3')?.textContent ?? '';
  return caption.split(/[:;(]/)[0].trim().slice(0, 28) || 'table';
}

/**
 * The charts and the 3-D path of the panels on display take the frame's height left. A chart
 * takes a new size in a microtask (uPlot): each measure waits for the sizes set before it.
 */
async function fitCharts(state) {
  await null;
  const groups = [['states-grid', state.plots.states], ['theta-grid', state.plots.theta], ['errors-grid', state.plots.errors], ['forecast-grid', state.plots.forecast ? [state.plots.forecast] : []]];
  for (const [id, plots] of groups) {
    const grid = document.getElementById(id);
    const shown = plots.filter((p) => !p.wrap.hidden);
    if (!shown.length || grid.closest('[data-plot]').hidden) continue;
    const rows = new Set(shown.map((p) => p.wrap.offsetTop)).size;
    const gap = parseFloat(getComputedStyle(grid).rowGap) || 0;
    const free = window.innerHeight - grid.getBoundingClientRect().top - window.scrollY - BOTTOM - after(grid);
    const per = Math.floor((free - gap * (rows - 1)) / rows);
    for (const p of shown) {
      const title = p.wrap.querySelector('.u-title')?.offsetHeight ?? 0;
      p.resize(Math.max(48, per - title));
    }
    await null;
    // A title that wraps anew at the chart's final width makes its row taller: shrink again.
    const over = grid.getBoundingClientRect().bottom + after(grid) - (window.innerHeight - window.scrollY - BOTTOM);
    if (over > 0) for (const p of shown) p.resize(Math.max(48, p.u.height - Math.ceil(over / rows)));
  }
  const canvas = document.getElementById('path3d');
  if (state.path && !canvas.closest('[data-plot]').hidden) {
    const free = window.innerHeight - canvas.getBoundingClientRect().top - window.scrollY - BOTTOM - after(canvas);
    state.path.resize(Math.max(100, Math.floor(free)));
  }
}

/** Height (px) of what follows `el` inside its panel (a note under the charts). */
function after(el) {
  let h = 0;
  for (let n = el.nextElementSibling; n; n = n.nextElementSibling) h += n.offsetHeight;
  return h;
}

/** Zooms a panel's content out (CSS zoom) until it fits the frame's width and height. */
function zoomToFit(panel) {
  if (!panel || panel.hidden) return;
  panel.style.zoom = '';
  const box = panel.getBoundingClientRect();
  const w = Math.max(panel.scrollWidth, box.width);
  const h = box.bottom + window.scrollY;
  const z = Math.min(1, (document.documentElement.clientWidth - 2 * box.left) / w, (window.innerHeight - box.top - window.scrollY - BOTTOM) / (h - box.top - window.scrollY));
  if (z < 1) panel.style.zoom = String(Math.max(0.3, Math.floor(z * 100) / 100));
}
