// Sharing: the short link of "Copy link" and the "Embed" dialog that writes the iframe
// snippet for the chosen panels. Text only (textContent / value), no markup from the URL.
import { shortLink, PLOTS } from './url.js';

const NAMES = { path: '3-D path', states: 'position and orientation', theta: 'θ̂ against the truth', errors: 'inference error', forecast: 'forecast error against horizon', sweep: 'seed sweep', family: 'drone family', tables: 'tables' };

/**
 * The short link of `scenario` (nearest preset + the differing fields), keeping the page's
 * other query parameters.
 * @param {object} scenario
 * @param {{ id: string, json: string }[]} presets
 * @param {URLSearchParams} [query]
 */
export function linkFor(scenario, presets, query = new URLSearchParams(location.search)) {
  const map = Object.fromEntries(presets.map((p) => [p.id, JSON.parse(p.json)]));
  return shortLink(location.origin + location.pathname, scenario, map, query);
}

/**
 * Wires the "Copy link" button: copies the short link of the current scenario (also kept in
 * the button's `data-link`); where the clipboard is refused, `say(text)` shows the link.
 * @param {HTMLButtonElement} button
 * @param {() => { scenario: object, presets: object[] }} get
 * @param {(text: string) => void} say
 */
export function setupCopyLink(button, get, say) {
  button.addEventListener('click', async () => {
    const { scenario, presets } = get();
    const link = linkFor(scenario, presets);
    button.dataset.link = link;
    try {
      await navigator.clipboard.writeText(link);
      button.textContent = 'Link copied';
    } catch {
      say(`Copy this link: ${link}`);
    }
    setTimeout(() => { button.textContent = 'Copy link'; }, 1500);
  });
}

/**
 * Wires the "Embed" button: a dialog with a checkbox per panel and the iframe snippet
 * (800×600, `?embed=1&plots=…` and the short link of the current scenario; `loading="lazy"`:
 * the browser loads a frame far below the fold only as it nears the viewport).
 * @param {HTMLButtonElement} button
 * @param {HTMLDialogElement} dialog
 * @param {() => { scenario: object, presets: object[] }} get
 */
export function setupEmbed(button, dialog, get) {
  const boxes = dialog.querySelector('.embed-panels');
  const out = dialog.querySelector('textarea');
  for (const p of PLOTS) {
    const label = document.createElement('label');
    const c = document.createElement('input');
    c.type = 'checkbox';
    c.value = p;
    c.checked = p === 'path' || p === 'theta';
    c.addEventListener('change', () => update());
    label.append(c, ` ${NAMES[p] ?? p}`);
    boxes.appendChild(label);
  }
  const update = () => {
    const plots = [...boxes.querySelectorAll('input:checked')].map((c) => c.value);
    const q = new URLSearchParams({ embed: '1', plots: plots.join(',') });
    const { scenario, presets } = get();
    const src = linkFor(scenario, presets, q);
    out.value = `<iframe src="${src.replace(/&/g, '&amp;').replace(/"/g, '&quot;')}" width="800" height="600" loading="lazy" style="border:0" title="cloe-drone playground"></iframe>`;
  };
  button.addEventListener('click', () => {
    update();
    dialog.showModal();
    out.select();
  });
  dialog.querySelector('.embed-copy').addEventListener('click', async () => {
    try {
      await navigator.clipboard.writeText(out.value);
      dialog.querySelector('.embed-copy').textContent = 'Copied';
    } catch {
      out.select();
    }
  });
  dialog.querySelector('.embed-close').addEventListener('click', () => dialog.close());
}
