//! Standard output that ends quietly when its reader goes away.
//!
//! Rust ignores `SIGPIPE`, so a write to a closed pipe (`crane models | head -3`) returns an
//! [`io::ErrorKind::BrokenPipe`] error, which `println!` turns into a panic. Commands write
//! through [`emit`] instead: a broken pipe ends the output early with
//! [`Emitted::ReaderGone`], any other write error is a failed command.

use std::io::{self, BufWriter, Write};

use crate::error::{failed, Error};

/// How writing to standard output ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Emitted {
    /// Everything was written and flushed.
    Complete,
    /// The reader closed the pipe; the rest of the output was dropped on purpose.
    ReaderGone,
}

/// Classifies the result of writing to standard output: a broken pipe is the reader going
/// away (not an error), anything else is a failure with a sentence.
pub fn classify(result: io::Result<()>) -> Result<Emitted, Error> {
    match result {
        Ok(()) => Ok(Emitted::Complete),
        Err(e) if e.kind() == io::ErrorKind::BrokenPipe => Ok(Emitted::ReaderGone),
        Err(e) => Err(failed(format!("cannot write to standard output: {e}."))),
    }
}

/// Runs `write` on a locked, buffered standard output and flushes it; see [`classify`].
pub fn emit(write: impl FnOnce(&mut dyn Write) -> io::Result<()>) -> Result<Emitted, Error> {
    let stdout = io::stdout();
    let mut out = BufWriter::new(stdout.lock());
    let result = write(&mut out).and_then(|()| out.flush());
    // Dropping `out` after a broken pipe retries the flush once and ignores its failure.
    classify(result)
}

/// Writes `text` to standard error, ignoring failures: diagnostics must never turn a
/// finished command into a failed one.
pub fn note(text: &str) {
    let mut err = io::stderr().lock();
    let _ = err.write_all(text.as_bytes());
    let _ = err.flush();
}
