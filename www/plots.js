// Time-series plots on uPlot (legend with hover read-out, click a legend entry to hide a
// series, drag to zoom, double-click to reset).
import uPlot from './vendor/uPlot.esm.js';
import { theme } from './theme.js';

/** Colours of the truth and the measurements; the cases' come from `caseStyles` (state.js). */
export const COLORS = {
  /** Near-black, or near-white in the dark theme. */
  get truth() {
    return theme().truth;
  },
  measured: 'rgba(120, 130, 140, 0.45)',
};

/** The truth's dash pattern (drawn last, on top of the cases). */
export const TRUTH_DASH = [5, 4];

/** Theorem 1's practical bound μ1: grey and dotted, unlike the dashed truth. */
export const BOUND = { color: '#6e7781', dash: [1.5, 3] };

/**
 * A y axis as wide as its longest tick label (so that no tick is clipped), at least `min` px.
 * @param {number} min
 */
function fittedAxisSize(min) {
  return (u, values, axisIdx, cycleNum) => {
    const axis = u.axes[axisIdx];
    if (cycleNum > 1) return axis._size;
    const longest = (values ?? []).reduce((a, v) => (String(v).length > a.length ? String(v) : a), '');
    u.ctx.font = axis.font[0];
    const text = longest ? u.ctx.measureText(longest).width / (window.devicePixelRatio || 1) : 0;
    return Math.max(min, Math.ceil(text + axis.ticks.size + axis.gap + 4));
  };
}

/** The last non-null value of series `si` (what a legend shows while the cursor is away). */
function lastValue(u, si) {
  const d = u.data[si] ?? [];
  for (let i = d.length - 1; i >= 0; i--) if (d[i] != null) return d[i];
  return null;
}

/** An axis in the dark theme's colours (as it is in the light theme, uPlot's own). */
function themed(axis) {
  const t = theme();
  if (!t.dark) return axis;
  return { ...axis, stroke: t.fg, grid: { stroke: 'rgba(240, 246, 252, 0.1)', width: 1 }, ticks: { stroke: 'rgba(240, 246, 252, 0.15)', width: 1 } };
}

function plotWidth(container, min = 220) {
  return Math.max(min, Math.floor(container.clientWidth || 300));
}

/**
 * One uPlot chart. `series` = [{ label, color, width?, dash?, points? }] (`points`: mark
 * each sample, for sparse series); data arrays given
 * to `setData` must be as long as `t` (missing samples as null, drawn as gaps).
 */
export class TimePlot {
  /**
   * `compact` (embeds): a third less tall, no legend (the page's key names the series), the
   * title `short` if given, y ticks as wide as their labels.
   * `x`: the x axis' name and label (default time, `{ name: 't', label: 't (s)' }`).
   */
  constructor(container, { title, short = title, unit, series, height = 190, sync = null, log = false, compact = false, x = { name: 't', label: 't (s)' } }) {
    if (compact) height = Math.round(height * 0.62);
    if (compact) title = short;
    this.wrap = document.createElement('div');
    this.wrap.className = 'plot';
    // Reachable by keyboard: a focusable figure named by its title (the legend reads values).
    this.wrap.tabIndex = 0;
    this.wrap.setAttribute('role', 'figure');
    this.wrap.setAttribute('aria-label', x.name === 't' ? `${title}: chart over time t; its legend lists the values at the end of the run` : `${title}: chart against ${x.name}; its legend lists the values at the largest ${x.name}`);
    container.appendChild(this.wrap);
    // The full page's download of the chart as a PNG image (snapshot.js, loaded on first use).
    if (!compact) {
      const png = document.createElement('button');
      png.type = 'button';
      png.className = 'small plot-png';
      png.textContent = 'PNG';
      png.title = `Download “${title}” as a PNG image (2×)`;
      png.setAttribute('aria-label', `Download ${title} as PNG`);
      png.addEventListener('click', () => import('./snapshot.js').then((m) => m.savePlot(this, title)));
      this.wrap.appendChild(png);
    }
    this.series = series;
    this.compact = compact;
    const opts = {
      title,
      width: plotWidth(this.wrap, compact ? 110 : 220),
      height,
      scales: log ? { x: { time: false }, y: { distr: 3 } } : { x: { time: false } },
      legend: { live: true, show: !compact },
      cursor: sync ? { sync: { key: sync } , drag: { x: true, y: false } } : { drag: { x: true, y: false } },
      // Compact: no axis labels (the title names the quantity, the key says t is in s).
      axes: (compact ? [{ size: 26 }, { size: fittedAxisSize(36) }] : [
        { label: x.label, size: 36, labelSize: 14 },
        { label: unit, size: 58, labelSize: 16 },
      ]).map(themed),
      series: [
        // Away from the plot the legend reads the end of the run, not "–".
        { label: x.name, value: (u, v, si, idx) => { const t = idx == null ? lastValue(u, 0) : v; return t == null ? '' : `${t.toFixed(2)} s${idx == null ? (x.name === 't' ? ' (end)' : ' (largest)') : ''}`; } },
        ...series.map((s) => ({
          label: s.label,
          stroke: s.color,
          width: s.width ?? 1.5,
          dash: s.dash,
          points: s.points ? { show: true, size: 6, fill: s.color } : { show: false },
          spanGaps: false,
          value: (u, v, si, idx) => {
            // Away from the plot: the end of the run, or when the series' case diverged.
            if (idx == null && this.stopped[si - 1] != null) return `diverged at t = ${this.stopped[si - 1].toFixed(2)} s`;
            const x = idx == null ? lastValue(u, si) : v;
            return x == null ? '–' : fmt(x);
          },
        })),
      ],
    };
    // The uPlot chart is made on first use (`u`): an embed makes its charts one per task
    // while its run computes (`ready`), so that no task of the page grows long.
    this.opts = opts;
    this.chart = null;
    /** Series shown or hidden before the chart was made: index → shown. */
    this.shows = new Map();
    /** Per series (0-based, as `series`): the time its case diverged (s), or null. */
    this.stopped = [];
  }

  /** The uPlot chart (made now if it was not yet). */
  get u() {
    if (!this.chart) {
      this.opts.width = plotWidth(this.wrap, this.compact ? 110 : 220);
      this.chart = new uPlot(this.opts, [[], ...this.series.map(() => [])], this.wrap);
      for (const [i, on] of this.shows) this.show(i, on);
      this.shows.clear();
    }
    return this.chart;
  }

  /** Makes the chart now (see `u`). */
  ready() {
    return this.u;
  }

  /** Removes the chart. */
  destroy() {
    this.chart?.destroy();
    this.chart = null;
  }

  /** Shows or hides series `i` (1-based, as uPlot counts: 0 is t). */
  show(i, on) {
    if (!this.chart) {
      this.shows.set(i, on);
      return;
    }
    if (this.u.series[i] && this.u.series[i].show !== on) this.u.setSeries(i, { show: on });
  }

  /**
   * The series' data; `stopped[i]` (optional) is the time series `i`'s case diverged (its
   * legend says so instead of showing its last value as if final), or null.
   */
  setData(t, arrays, stopped = []) {
    this.stopped = stopped;
    this.u.setData([t, ...arrays]);
  }

  /** Fits the chart to its box's width; `height` (px, without the title) if given. */
  resize(height = this.chart?.height ?? this.opts.height) {
    const width = plotWidth(this.wrap, this.compact ? 110 : 220);
    if (!this.chart) {
      Object.assign(this.opts, { width, height });
      return;
    }
    this.u.setSize({ width, height });
  }

  /** Pixel canvas of the chart (for tests). */
  canvas() {
    return this.wrap.querySelector('canvas');
  }
}

/** A number for tables and legends: 4 decimals, or 4 significant digits in exponent form. */
export function fmt(v) {
  const a = Math.abs(v);
  if (a !== 0 && (a < 1e-3 || a >= 1e5)) return v.toExponential(3);
  return v.toFixed(4);
}
