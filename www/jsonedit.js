// The scenario JSON editor's pure helpers (no DOM, no wasm: unit-tested in Node): a compact
// layout for the editor and the merge of the editor's edits into the current scenario.
import { isObject } from './util.js';

/**
 * `value` as JSON indented by two spaces, with every array of numbers, strings or booleans
 * (and every small object of such values) on one line, so the editor shows one field a line
 * rather than one number a line.
 * @param {unknown} value
 * @returns {string}
 */
export function formatJson(value) {
  const flat = (v) => v === null || typeof v !== 'object';
  const oneLine = (v) => (Array.isArray(v) ? v.every(flat) : Object.values(v).every(flat) && Object.keys(v).length <= 4);
  const out = (v, indent) => {
    if (flat(v)) return JSON.stringify(v);
    if (oneLine(v)) {
      const inner = Array.isArray(v) ? v.map((x) => JSON.stringify(x)).join(', ')
        : Object.entries(v).map(([k, x]) => `${JSON.stringify(k)}: ${JSON.stringify(x)}`).join(', ');
      return Array.isArray(v) ? `[${inner}]` : inner ? `{ ${inner} }` : '{}';
    }
    const pad = indent + '  ';
    const items = Array.isArray(v) ? v.map((x) => pad + out(x, pad))
      : Object.entries(v).map(([k, x]) => `${pad}${JSON.stringify(k)}: ${out(x, pad)}`);
    if (!items.length) return Array.isArray(v) ? '[]' : '{}';
    return `${Array.isArray(v) ? '[' : '{'}\n${items.join(',\n')}\n${indent}${Array.isArray(v) ? ']' : '}'}`;
  };
  return out(value, '');
}

const same = (a, b) => JSON.stringify(a) === JSON.stringify(b);

/**
 * Applies what changed from `base` (the scenario the editor was showing) to `edited` (the
 * editor's text, parsed) onto `current` (the scenario now in effect, which the controls may
 * have changed meanwhile): fields the editor left as they were keep `current`'s value, so an
 * Apply never reverts an edit made elsewhere. Objects are merged field by field; arrays and
 * other values are replaced whole, and so is a one-key object whose key changed (a variant:
 * `{ "constant": 0 }` → `{ "sine": … }`). A field removed in the editor is removed. Pure: returns a
 * new object.
 * @param {unknown} base
 * @param {unknown} edited
 * @param {unknown} current
 * @returns {unknown}
 */
export function applyEdits(base, edited, current) {
  if (same(base, edited)) return structuredClone(current);
  if (!isObject(base) || !isObject(edited) || !isObject(current)) return structuredClone(edited);
  // A one-key object whose key changed is another variant (`{ constant }` → `{ sine }`).
  const variant = (o) => Object.keys(o).length === 1;
  if (variant(base) && variant(edited) && Object.keys(base)[0] !== Object.keys(edited)[0]) return structuredClone(edited);
  const out = structuredClone(current);
  for (const k of Object.keys(edited)) {
    if (!(k in base)) out[k] = structuredClone(edited[k]);
    else if (!same(base[k], edited[k])) out[k] = k in current ? applyEdits(base[k], edited[k], current[k]) : structuredClone(edited[k]);
  }
  for (const k of Object.keys(base)) if (!(k in edited)) delete out[k];
  return out;
}
