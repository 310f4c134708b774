// Time-series plots on uPlot (legend with hover read-out, click a legend entry to hide a
// series, drag to zoom, double-click to reset). Colors are shared with the 3-D view.
import uPlot from './vendor/uPlot.esm.js';

export const COLORS = {
  truth: '#1f2328',
  measured: 'rgba(120, 130, 140, 0.45)',
  cases: { 1: '#1f6feb', 2: '#d4730b', 3: '#1a7f37' },
};

export const CASE_NAMES = { 1: 'Case 1 physics', 2: 'Case 2 admittance', 3: 'Case 3 nested' };
/** Short legend labels for the small plots. */
export const CASE_SHORT = { 1: 'C1', 2: 'C2', 3: 'C3' };

function plotWidth(container) {
  return Math.max(220, Math.floor(container.clientWidth || 300));
}

/**
 * One uPlot chart. `series` = [{ label, color, width?, dash?, points? }]; data arrays given
 * to `setData` must be as long as `t` (missing samples as null, drawn as gaps).
 */
export class TimePlot {
  constructor(container, { title, unit, series, height = 190, sync = null, log = false }) {
    this.wrap = document.createElement('div');
    this.wrap.className = 'plot';
    container.appendChild(this.wrap);
    this.series = series;
    const opts = {
      title,
      width: plotWidth(this.wrap),
      height,
      scales: log ? { x: { time: false }, y: { distr: 3 } } : { x: { time: false } },
      legend: { live: true },
      cursor: sync ? { sync: { key: sync } , drag: { x: true, y: false } } : { drag: { x: true, y: false } },
      axes: [
        { label: 't (s)', size: 36, labelSize: 14 },
        { label: unit, size: 58, labelSize: 16 },
      ],
      series: [
        { label: 't', value: (u, v) => (v == null ? '–' : v.toFixed(2) + ' s') },
        ...series.map((s) => ({
          label: s.label,
          stroke: s.color,
          width: s.width ?? 1.5,
          dash: s.dash,
          points: { show: false },
          spanGaps: false,
          value: (u, v) => (v == null ? '–' : fmt(v)),
        })),
      ],
    };
    this.u = new uPlot(opts, [[], ...series.map(() => [])], this.wrap);
  }

  setData(t, arrays) {
    this.u.setData([t, ...arrays]);
  }

  resize() {
    this.u.setSize({ width: plotWidth(this.wrap), height: this.u.height });
  }

  /** Pixel canvas of the chart (for tests). */
  canvas() {
    return this.wrap.querySelector('canvas');
  }
}

export function fmt(v) {
  const a = Math.abs(v);
  if (a !== 0 && (a < 1e-3 || a >= 1e5)) return v.toExponential(3);
  return v.toFixed(4);
}
