//! A small progress display for the terminal, on stderr.
//!
//! On a terminal it redraws one line with `\r`: a bar, `done/total`, the current item and the
//! elapsed time. Otherwise (a pipe, CI logs) it prints one line per finished item.

use std::io::{IsTerminal, Write};
use std::time::{Duration, Instant};

/// Progress over a known number of items (e.g. the 8 tests and 7 sweep runs).
#[derive(Debug)]
pub struct Progress {
    total: usize,
    done: usize,
    started: Instant,
    item_started: Instant,
    current: String,
    tty: bool,
    quiet: bool,
}

/// Width of the bar in characters.
const BAR: usize = 24;

impl Progress {
    /// A display for `total` items; redraws in place iff stderr is a terminal.
    pub fn new(total: usize) -> Self {
        let now = Instant::now();
        Self {
            total,
            done: 0,
            started: now,
            item_started: now,
            current: String::new(),
            tty: std::io::stderr().is_terminal(),
            quiet: false,
        }
    }

    /// A display that prints nothing (for `--quiet` and tests).
    pub fn hidden(total: usize) -> Self {
        Self {
            quiet: true,
            ..Self::new(total)
        }
    }

    /// Marks the start of an item called `name`.
    pub fn start(&mut self, name: &str) {
        self.current = name.to_string();
        self.item_started = Instant::now();
        if self.tty && !self.quiet {
            let line = self.bar_line("running");
            Self::emit(&format!("\r{line}\x1b[K"));
        }
    }

    /// Marks the current item finished with a short outcome (e.g. `ok`, `FAILED: ...`);
    /// returns the item's elapsed time.
    pub fn finish(&mut self, outcome: &str) -> Duration {
        let took = self.item_started.elapsed();
        self.done += 1;
        if !self.quiet {
            let line = format!(
                "[{}/{}] {} {} ({:.2} s)",
                self.done,
                self.total,
                self.current,
                outcome,
                took.as_secs_f64()
            );
            if self.tty {
                Self::emit(&format!("\r{line}\x1b[K\n"));
                if self.done < self.total {
                    let bar = self.bar_line("");
                    Self::emit(&format!("\r{bar}\x1b[K"));
                }
            } else {
                Self::emit(&format!("{line}\n"));
            }
        }
        took
    }

    /// Prints a message on its own line without breaking the bar (e.g. a warning).
    pub fn note(&mut self, msg: &str) {
        if self.quiet {
            return;
        }
        if self.tty {
            let bar = if self.done < self.total {
                self.bar_line("running")
            } else {
                String::new()
            };
            Self::emit(&format!("\r{msg}\x1b[K\n{bar}"));
        } else {
            Self::emit(&format!("{msg}\n"));
        }
    }

    /// Items finished so far.
    pub fn done(&self) -> usize {
        self.done
    }

    /// Time since [`new`](Self::new).
    pub fn elapsed(&self) -> Duration {
        self.started.elapsed()
    }

    /// `[#####-----] 3/15 test4 running 1.2 s`.
    pub fn bar_line(&self, state: &str) -> String {
        let filled = (BAR * self.done.min(self.total))
            .checked_div(self.total)
            .unwrap_or(BAR);
        format!(
            "[{}{}] {}/{} {} {} {:.1} s",
            "#".repeat(filled),
            "-".repeat(BAR - filled),
            self.done,
            self.total,
            self.current,
            state,
            self.started.elapsed().as_secs_f64()
        )
    }

    fn emit(s: &str) {
        // A closed stderr must not abort a study; progress is best effort.
        let mut err = std::io::stderr().lock();
        let _ = err.write_all(s.as_bytes());
        let _ = err.flush();
    }
}
