//! `crane models`.

use super::CliError;
use crane::report::stdout::emit;
use std::io::{self, Write};

/// Prints every built-in model: its key, file and study, its states, inputs and parameters (a closed standard
/// output ends the listing quietly).
pub fn run() -> Result<(), CliError> {
    emit(write_all).map(drop)
}

fn write_all(out: &mut dyn Write) -> io::Result<()> {
    for m in crane::registry::models() {
        let info = m.info();
        let study = m
            .study_path()
            .unwrap_or_else(|| "none (the default study)".to_string());
        writeln!(out, "{}", m.key())?;
        writeln!(out, "  file:  {}  (name {})", m.file(), info.name)?;
        writeln!(out, "  study: {study}")?;
        writeln!(out, "  {}", info.doc.trim())?;
        writeln!(out, "  states:  {}", info.states.join(", "))?;
        let coords: Vec<String> = info
            .coordinates
            .iter()
            .map(|c| format!("{} [{}]", c.name, c.unit))
            .collect();
        writeln!(out, "  coordinates: {}", coords.join(", "))?;
        for i in info.inputs {
            let coord = info.coordinates.get(i.drives).map_or("?", |c| c.name);
            let limits = i
                .limits
                .map_or(String::new(), |(lo, hi)| format!(", limits [{lo}, {hi}]"));
            writeln!(
                out,
                "  input {} [{}] on {coord}: {}{limits}",
                i.name, i.unit, i.doc
            )?;
        }
        let outputs: Vec<&str> = info
            .outputs
            .iter()
            .filter_map(|&k| info.states.get(k).copied())
            .collect();
        writeln!(out, "  measured: {}", outputs.join(", "))?;
        writeln!(out, "  parameters:")?;
        for p in info.params {
            writeln!(
                out,
                "    {:<4} = {:<10} {:<8} {}",
                p.name, p.default, p.unit, p.doc
            )?;
        }
        writeln!(out)?;
    }
    Ok(())
}
