//! Progress bars for long work: drawn on standard error when it is a
//! terminal, hidden otherwise (CI, pipes) and under `-q`, in one style for
//! every command.

use indicatif::{ProgressBar, ProgressStyle};

/// A bar of `len` steps: `{what} [=====>    ] 3/10 {unit}, 2s`.
pub fn bar(len: u64, what: &str, unit: &str) -> ProgressBar {
    let bar = quiet_unless_wanted(ProgressBar::new(len));
    let template = format!("{{msg}} [{{bar:30}}] {{pos}}/{{len}} {unit}, {{elapsed}}");
    bar.set_style(
        ProgressStyle::with_template(&template).unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar.set_message(what.to_string());
    bar
}

/// A spinner for work of unknown length: `{what} ⠋ {msg} 2s`.
pub fn spinner(what: &str) -> ProgressBar {
    let bar = quiet_unless_wanted(ProgressBar::new_spinner());
    let template = format!("{what} {{spinner}} {{msg}} {{elapsed}}");
    bar.set_style(
        ProgressStyle::with_template(&template)
            .unwrap_or_else(|_| ProgressStyle::default_spinner()),
    );
    bar
}

/// Hidden under `-q` (indicatif already hides bars off a terminal).
fn quiet_unless_wanted(bar: ProgressBar) -> ProgressBar {
    if crate::process::global().quiet {
        bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    bar
}

/// The experiments' progress ([`relplan_experiment::Progress`]) on a bar.
pub struct Bar(pub ProgressBar);

impl relplan_experiment::Progress for Bar {
    fn start(&self, total: u64) {
        self.0.set_length(total);
    }
    fn step(&self) {
        self.0.inc(1);
    }
}
