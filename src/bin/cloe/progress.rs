//! Progress of long runs on stderr, drawn only when stderr is a terminal: redirected to a file
//! or a CI log it prints nothing, so that such logs hold only the results and the errors.

use indicatif::{ProgressBar, ProgressFinish, ProgressStyle};
use std::io::IsTerminal;

/// A progress bar labelled `label` counting `unit` (runs, seeds); `update` is safe to call
/// from the worker threads of a sweep or a family.
pub struct Bar {
    bar: ProgressBar,
    /// What the line says once done (no bar, no estimate left).
    done: ProgressStyle,
}

impl Bar {
    /// A bar of `total` items that shows `label: [bar] done/total unit (elapsed, eta)`.
    pub fn count(label: &'static str, unit: &'static str, total: usize) -> Self {
        Self::styled(
            label,
            total as u64,
            &format!("{{prefix}}: [{{bar:30}}] {{pos}}/{{len}} {unit} ({{elapsed}}, eta {{eta}})"),
            &format!("{{prefix}}: {{pos}}/{{len}} {unit} in {{elapsed}}"),
        )
    }

    /// A bar of a fraction done, shown in per cent.
    pub fn fraction(label: &'static str) -> Self {
        Self::styled(
            label,
            1000,
            "{prefix}: [{bar:30}] {percent}% ({elapsed}, eta {eta})",
            "{prefix}: done in {elapsed}",
        )
    }

    fn styled(label: &'static str, total: u64, running: &str, done: &str) -> Self {
        let bar = if std::io::stderr().is_terminal() {
            ProgressBar::new(total)
        } else {
            ProgressBar::hidden()
        };
        let style = |t| ProgressStyle::with_template(t).expect("the templates are valid");
        // Dropped before `finish` (an error stopped the run): the bar is cleared, so that the
        // error line stands alone.
        let bar = bar
            .with_style(style(running).progress_chars("=> "))
            .with_prefix(label)
            .with_finish(ProgressFinish::AndClear);
        Self {
            bar,
            done: style(done),
        }
    }

    /// `done` of `total` items finished (the callback of the library's sweep and family).
    pub fn update(&self, done: usize, total: usize) {
        self.bar.set_length(total as u64);
        self.bar.set_position(done as u64);
    }

    /// A fraction `f` in [0, 1] done.
    pub fn set_fraction(&self, f: f64) {
        self.bar
            .set_position((f.clamp(0.0, 1.0) * 1000.0).round() as u64);
    }

    /// Leaves the bar at its final state, as a line of what was done and how long it took.
    pub fn finish(self) {
        self.bar.set_style(self.done);
        self.bar.finish();
    }
}
