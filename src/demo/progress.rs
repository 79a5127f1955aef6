//! What the demo says while it prepares: a progress bar on a terminal, plain lines otherwise
//! (a log file or a CI job gets no control codes).

use std::io::IsTerminal;
use std::time::Duration;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// The bar redraws this often, so a long step still shows the demo is alive.
const TICK: Duration = Duration::from_millis(120);

/// Steps of known number, each announced as it starts.
pub struct Progress {
    bar: Option<ProgressBar>,
    steps: u64,
    done: u64,
}

impl Progress {
    /// A bar when stderr is a terminal, lines on stdout otherwise.
    pub fn new(steps: u64) -> Self {
        let bar = std::io::stderr().is_terminal().then(|| {
            let bar = ProgressBar::with_draw_target(Some(steps), ProgressDrawTarget::stderr());
            bar.set_style(
                ProgressStyle::with_template("{spinner} [{bar:24}] {pos}/{len} {msg} ({elapsed})")
                    .expect("a valid template")
                    .progress_chars("=> "),
            );
            bar.enable_steady_tick(TICK);
            bar
        });
        Self {
            bar,
            steps,
            done: 0,
        }
    }

    /// Marks the previous step done and announces the next.
    pub fn step(&mut self, what: &str) {
        match &self.bar {
            Some(bar) => {
                bar.set_position(self.done);
                bar.set_message(what.to_owned());
            }
            None => println!("[{}/{}] {what}…", self.done + 1, self.steps),
        }
        self.done += 1;
    }

    /// Clears the bar, leaving `summary` as the line that stays.
    pub fn finish(&self, summary: &str) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
        println!("{summary}");
    }
}
