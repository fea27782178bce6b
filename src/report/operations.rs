//! The files of the operations that write a folder: a model's whole study (`crane run`) and
//! the comparison of every law (`crane compare`), staged and published together.

use std::path::Path;

use super::outputs::stage_comparison;
use super::publish::Staging;
use crate::compare::{effort_svg, markdown, timing_markdown, Comparison};
use crate::error::{failed, Error};
use crate::simulate::StudyRun;
use crane_runtime::model::CraneModel;

/// Writes the study `run` of the model `M` (key `key`) into `dir`: per test the CSV, figures
/// and replay, and `tables.md` with the settings; returns the settings and the tables as
/// text, for the terminal.
pub fn write_study<M, const NQ: usize, const NX: usize, const NU: usize>(
    dir: &Path,
    key: &str,
    run: &StudyRun<M::Params, NX, NU>,
) -> Result<String, Error>
where
    M: CraneModel<NQ, NX, NU>,
{
    let mut staging = Staging::new(dir)?;
    for traj in &run.tests {
        staging.run_outputs_of::<M, NQ, NX, NU>(&run.plant, traj, &traj.test)?;
    }
    let header = &run.header;
    let markdown = run.report.markdown().map_err(|e| failed(e.to_string()))?;
    let text = format!(
        "# {key} study\n\nThe tests are of this project's design; the paper prints no setpoints.\n\n## Settings\n\n{header}\n{markdown}",
    );
    staging.write("tables.md", text.as_bytes())?;
    staging.publish()?;
    let tables = run.report.text().map_err(|e| failed(e.to_string()))?;
    Ok(format!("{header}\n{tables}"))
}

/// Writes the comparison `c` of the model `M` (key `key`) into `dir`: `compare.md`,
/// `compare_timing.md`, and per test the figure, the replay page and (when the comparison
/// has the effort sweep) the effort figure; returns the report (`compare.md`).
pub fn write_comparison<M, const NQ: usize, const NX: usize, const NU: usize>(
    dir: &Path,
    key: &str,
    c: &Comparison<M::Params, NX, NU>,
) -> Result<String, Error>
where
    M: CraneModel<NQ, NX, NU>,
{
    let mut staging = Staging::new(dir)?;
    let text = markdown(key, &c.header, &c.tests);
    for (i, t) in c.tests.iter().enumerate() {
        let runs: Vec<_> = c.runs.iter().filter(|r| r.test == i).collect();
        let trajs: Vec<_> = runs.iter().map(|r| (r.law.name(), &r.trajectory)).collect();
        if let Some(plant) = runs.first().map(|r| &r.plant) {
            stage_comparison::<M, NQ, NX, NU>(&mut staging, plant, &t.test, &trajs)?;
        }
        if c.sweep {
            let svg = effort_svg(t).map_err(|e| {
                failed(format!("cannot draw the effort figure of {}: {e}.", t.test))
            })?;
            staging.write(&format!("compare_effort_{}.svg", t.test), svg.as_bytes())?;
        }
    }
    staging.write("compare.md", text.as_bytes())?;
    staging.write(
        "compare_timing.md",
        timing_markdown(key, &c.tests).as_bytes(),
    )?;
    staging.publish()?;
    Ok(text)
}
