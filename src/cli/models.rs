//! `crane models`.

use super::CliError;

/// Prints every built-in model with its states, inputs and parameters.
pub fn run() -> Result<(), CliError> {
    for m in crane::registry::models() {
        let info = m.info();
        let study = m.study_path().unwrap_or("none (the default study)");
        println!(
            "{}  ({}, {}; study: {study})",
            m.key(),
            info.name,
            info.source_path
        );
        println!("  {}", info.doc.trim());
        println!("  states:  {}", info.states.join(", "));
        let coords: Vec<String> = info
            .coordinates
            .iter()
            .map(|c| format!("{} [{}]", c.name, c.unit))
            .collect();
        println!("  coordinates: {}", coords.join(", "));
        for i in info.inputs {
            let coord = info.coordinates.get(i.drives).map_or("?", |c| c.name);
            let limits = i
                .limits
                .map_or(String::new(), |(lo, hi)| format!(", limits [{lo}, {hi}]"));
            println!(
                "  input {} [{}] on {coord}: {}{limits}",
                i.name, i.unit, i.doc
            );
        }
        let outputs: Vec<&str> = info
            .outputs
            .iter()
            .filter_map(|&k| info.states.get(k).copied())
            .collect();
        println!("  measured: {}", outputs.join(", "));
        println!("  parameters:");
        for p in info.params {
            println!(
                "    {:<4} = {:<10} {:<8} {}",
                p.name, p.default, p.unit, p.doc
            );
        }
        println!();
    }
    Ok(())
}
