//! The progress bar of `lagoon dock` on stderr (hidden when stderr is not a terminal):
//! simulated time against the run's limit, the phase and the wall time.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use super::phase_name;
use crate::closed_loop::LoopSample;

/// Ticks of the bar per simulated second.
const TICKS_PER_S: f64 = 10.0;

/// A progress bar over simulated time.
pub struct Progress {
    bar: ProgressBar,
    max_time_s: f64,
    start_s: Option<f64>,
}

impl Progress {
    /// A bar for a run of at most `max_time_s` of simulated time.
    pub fn new(max_time_s: f64) -> Self {
        let bar = ProgressBar::with_draw_target(
            Some((max_time_s * TICKS_PER_S).round() as u64),
            ProgressDrawTarget::stderr(),
        );
        bar.set_style(
            ProgressStyle::with_template("{elapsed:>4} wall [{bar:32}] {msg}")
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
        );
        Self {
            bar,
            max_time_s,
            start_s: None,
        }
    }

    /// Shows the tick's simulated time since the first tick and its phase.
    pub fn tick(&mut self, sample: &LoopSample) {
        let elapsed_s = sample.time_s - *self.start_s.get_or_insert(sample.time_s);
        self.bar
            .set_position((elapsed_s * TICKS_PER_S).round() as u64);
        self.bar.set_message(format!(
            "{elapsed_s:5.1} / {:.0} s simulated  {}",
            self.max_time_s,
            phase_name(sample.phase)
        ));
    }

    /// Removes the bar from the terminal.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}
