//! Progress over a known number of items, on standard error, drawn by `indicatif`.
//!
//! On a terminal a bar is redrawn in place under the finished items: the bar, `done/total`, the
//! current item and the elapsed time; each finished item is printed above it as one line
//! (`[done/total] item outcome (seconds)`). Otherwise (a pipe, CI logs) nothing is drawn and no
//! escape code is written: each finished item is the same line, plain. Nothing goes to standard
//! output, which carries the commands' results.

use std::io::{IsTerminal, Write};
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressFinish, ProgressState, ProgressStyle};

/// Progress over a known number of items (e.g. the 8 tests and 7 sweep runs).
#[derive(Debug)]
pub struct Progress {
    bar: ProgressBar,
    current: String,
    item_started: Instant,
    shown: Shown,
}

/// Where the progress goes.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Shown {
    /// A bar redrawn on standard error, a terminal.
    Bar,
    /// One plain line per finished item on standard error, not a terminal.
    Lines,
    /// Nowhere.
    Nothing,
}

/// The bar's layout: `[#####-----] 3/15 test4 running 1.2 s`.
const TEMPLATE: &str = "[{bar:24}] {pos}/{len} {msg} {seconds}";

impl Progress {
    /// A display for `total` items: a bar iff standard error is a terminal, else plain lines.
    pub fn new(total: usize) -> Self {
        if std::io::stderr().is_terminal() {
            let style = ProgressStyle::with_template(TEMPLATE)
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .with_key(
                    "seconds",
                    |s: &ProgressState, w: &mut dyn std::fmt::Write| {
                        let _ = write!(w, "{:.1} s", s.elapsed().as_secs_f64());
                    },
                )
                .progress_chars("#-");
            let bar =
                ProgressBar::with_draw_target(Some(total as u64), ProgressDrawTarget::stderr())
                    .with_style(style)
                    // An error ending the command early is printed on a clean line.
                    .with_finish(ProgressFinish::AndClear);
            // The elapsed time moves while an item runs.
            bar.enable_steady_tick(Duration::from_millis(250));
            Self::with(bar, Shown::Bar)
        } else {
            Self::with(ProgressBar::hidden(), Shown::Lines).counting(total)
        }
    }

    /// A display that prints nothing (for `--quiet` and tests).
    pub fn hidden(total: usize) -> Self {
        Self::with(ProgressBar::hidden(), Shown::Nothing).counting(total)
    }

    fn with(bar: ProgressBar, shown: Shown) -> Self {
        Self {
            bar,
            current: String::new(),
            item_started: Instant::now(),
            shown,
        }
    }

    fn counting(self, total: usize) -> Self {
        self.bar.set_length(total as u64);
        self
    }

    /// Marks the start of an item called `name`.
    pub fn start(&mut self, name: &str) {
        self.current = name.to_string();
        self.item_started = Instant::now();
        self.bar.set_message(format!("{name} running"));
    }

    /// Marks the current item finished with a short outcome (e.g. `ok`, `FAILED: ...`);
    /// returns the item's elapsed time.
    pub fn finish(&mut self, outcome: &str) -> Duration {
        let took = self.item_started.elapsed();
        self.bar.inc(1);
        self.bar.set_message(self.current.clone());
        let line = format!(
            "[{}/{}] {} {} ({:.2} s)",
            self.done(),
            self.total(),
            self.current,
            outcome,
            took.as_secs_f64()
        );
        self.note(&line);
        if self.shown == Shown::Bar && self.done() >= self.total() {
            self.bar.finish_and_clear();
        }
        took
    }

    /// Prints a message on its own line without breaking the bar (e.g. a warning).
    pub fn note(&mut self, msg: &str) {
        match self.shown {
            Shown::Bar => self.bar.println(msg),
            Shown::Lines => {
                // A closed stderr must not abort a study; progress is best effort.
                let mut err = std::io::stderr().lock();
                let _ = writeln!(err, "{msg}");
                let _ = err.flush();
            }
            Shown::Nothing => {}
        }
    }

    /// Items finished so far.
    pub fn done(&self) -> usize {
        self.bar.position() as usize
    }

    /// Items in all.
    pub fn total(&self) -> usize {
        self.bar.length().unwrap_or(0) as usize
    }

    /// The current item and its state as the bar shows them (`test4 running`, or the last item
    /// alone once it finished).
    pub fn message(&self) -> String {
        self.bar.message()
    }

    /// Time since [`new`](Self::new).
    pub fn elapsed(&self) -> Duration {
        self.bar.elapsed()
    }
}
