// The page's colours for what is drawn on canvases (plots, the 3-D path): the CSS variables
// of the theme in effect (style.css: light, or dark when the system prefers it; an embed
// stays light).

/** Whether the dark theme is in effect. */
export const isDark = () => !document.body.classList.contains('embed') && window.matchMedia('(prefers-color-scheme: dark)').matches;

/**
 * The theme's colours: `{ dark, fg, muted, line, panel, truth }` (`truth`: the true state's
 * curves, near-black on light, near-white on dark).
 */
export function theme() {
  const css = getComputedStyle(document.body);
  const v = (name, fallback) => css.getPropertyValue(name).trim() || fallback;
  const dark = isDark();
  return {
    dark,
    fg: v('--fg', '#1f2328'),
    muted: v('--muted', '#57606a'),
    line: v('--line', '#d0d7de'),
    panel: v('--panel', '#ffffff'),
    truth: dark ? '#e6edf3' : '#1f2328',
  };
}
