//! The paper's Tables 1-4 (Section 6) and the extra tables users want, as Markdown and text.
//!
//! Table 1: tracking RMSE per state per test; Table 2: tracking RMSE under a change of
//! Delta a % of a plant parameter (the trolley mass M for the tower crane); Table 3: estimation
//! RMSE per state per test; Table 4: convergence time per state per test. Then: convergence per
//! setpoint segment (tests with setpoint changes), final errors, peak swing, peak inputs and
//! control energy, Riccati statistics. RMSE columns are printed times 10^3 as in the paper,
//! i.e. in units of 10^-3 of the state's SI unit.

use std::path::Path;

use super::error::ReportError;
use super::metrics::{Metrics, SettleParams};
use super::publish::write_atomic;

/// Everything the tables are made of: the runs of a study and how they were measured.
#[derive(Clone, Debug, PartialEq)]
pub struct StudyReport<const NX: usize, const NU: usize> {
    /// Model name, for the title.
    pub model: String,
    /// State names (empty: `x1`, `x2`, ...).
    pub state_names: Vec<String>,
    /// Input names (empty: `u1`, `u2`, ...).
    pub input_names: Vec<String>,
    /// The tests: (label such as `test1`, metrics).
    pub tests: Vec<(String, Metrics<NX, NU>)>,
    /// Label of the test the robustness sweep runs (e.g. `test5`) and the varied parameter
    /// (e.g. `trolley mass M`), for Table 2's caption.
    pub sweep_test: String,
    /// Name of the parameter changed by Delta a % in the plant only.
    pub sweep_parameter: String,
    /// The sweep: (Delta a in %, metrics).
    pub sweep: Vec<(f64, Metrics<NX, NU>)>,
    /// The convergence-time definition the metrics were computed with (for "Definitions").
    pub settle: SettleParams,
}

/// One rendered table: caption, header and rows of cells.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    /// Caption, e.g. `Table 1. Tracking RMSE x 10^3 ...`.
    pub caption: String,
    /// Column names; the first is the row label column.
    pub header: Vec<String>,
    /// Cells, one `Vec` per row, as long as `header`.
    pub rows: Vec<Vec<String>>,
}

impl Table {
    /// GitHub-flavoured Markdown (caption in bold, label column left, numbers right-aligned).
    pub fn to_markdown(&self) -> String {
        let esc = |s: &str| s.replace('|', "\\|");
        let mut out = format!("**{}**\n\n", self.caption);
        let line = |cells: &[String]| {
            let v: Vec<String> = cells.iter().map(|c| esc(c)).collect();
            format!("| {} |\n", v.join(" | "))
        };
        out.push_str(&line(&self.header));
        let align: Vec<String> = (0..self.header.len())
            .map(|i| if i == 0 { ":---".into() } else { "---:".into() })
            .collect();
        out.push_str(&format!("| {} |\n", align.join(" | ")));
        for row in &self.rows {
            out.push_str(&line(row));
        }
        out
    }

    /// Plain text with aligned columns, for the terminal.
    pub fn to_text(&self) -> String {
        let ncol = self.header.len();
        let width: Vec<usize> = (0..ncol)
            .map(|i| {
                std::iter::once(&self.header)
                    .chain(&self.rows)
                    .map(|r| r.get(i).map_or(0, |c| c.chars().count()))
                    .max()
                    .unwrap_or(0)
            })
            .collect();
        let line = |cells: &[String]| {
            let v: Vec<String> = (0..ncol)
                .map(|i| {
                    let c = cells.get(i).map_or("", String::as_str);
                    if i == 0 {
                        format!("{c:<w$}", w = width[i])
                    } else {
                        format!("{c:>w$}", w = width[i])
                    }
                })
                .collect();
            format!("{}\n", v.join("  ").trim_end())
        };
        let mut out = format!("{}\n", self.caption);
        out.push_str(&line(&self.header));
        let total = width.iter().sum::<usize>() + 2 * ncol.saturating_sub(1);
        out.push_str(&format!("{}\n", "-".repeat(total)));
        for row in &self.rows {
            out.push_str(&line(row));
        }
        out
    }
}

fn name(names: &[String], i: usize, prefix: &str) -> String {
    names
        .get(i)
        .cloned()
        .unwrap_or_else(|| format!("{prefix}{}", i + 1))
}

fn milli(v: f64) -> String {
    format!("{:.4}", v * 1e3)
}

fn seconds(v: Option<f64>) -> String {
    v.map_or_else(|| "never".into(), |s| format!("{s:.2}"))
}

impl<const NX: usize, const NU: usize> StudyReport<NX, NU> {
    fn check(&self) -> Result<(), ReportError> {
        for (field, names, n) in [
            ("state_names", &self.state_names, NX),
            ("input_names", &self.input_names, NU),
        ] {
            if !names.is_empty() && names.len() != n {
                return Err(ReportError::NameCount {
                    field,
                    expected: n,
                    found: names.len(),
                });
            }
        }
        let mut runs = self.all_runs();
        if let Some((label, first)) = runs.next() {
            for (other, m) in runs {
                if m.swing_indices != first.swing_indices {
                    return Err(ReportError::Inconsistent(format!(
                        "runs {label} and {other} use different swing indices"
                    )));
                }
            }
        }
        if self.sweep.iter().any(|(d, _)| !d.is_finite()) {
            return Err(ReportError::BadParameter(
                "non-finite Delta a in the sweep".into(),
            ));
        }
        Ok(())
    }

    fn sweep_label(&self, d: f64) -> String {
        format!("{} Δa = {d} %", self.sweep_test)
    }

    fn all_runs(&self) -> impl Iterator<Item = (String, &Metrics<NX, NU>)> {
        self.tests
            .iter()
            .map(|(l, m)| (l.clone(), m))
            .chain(self.sweep.iter().map(|(d, m)| (self.sweep_label(*d), m)))
    }

    /// `x1 (phi)`, ...: the caption says what the numbers are.
    fn state_header(&self) -> Vec<String> {
        std::iter::once(String::new())
            .chain((0..NX).map(|i| format!("x{} ({})", i + 1, name(&self.state_names, i, "x"))))
            .collect()
    }

    fn per_state(
        &self,
        caption: String,
        runs: Vec<(String, &Metrics<NX, NU>)>,
        cell: impl Fn(&Metrics<NX, NU>, usize) -> String,
    ) -> Table {
        let rows = runs
            .into_iter()
            .map(|(label, m)| {
                std::iter::once(label)
                    .chain((0..NX).map(|i| cell(m, i)))
                    .collect()
            })
            .collect();
        Table {
            caption,
            header: self.state_header(),
            rows,
        }
    }

    /// All tables, in order: Tables 1-4, then segments (if any test has setpoint changes),
    /// final error, peak swing, peak inputs and energy, Riccati statistics.
    pub fn tables(&self) -> Result<Vec<Table>, ReportError> {
        self.check()?;
        let tests: Vec<_> = self.tests.iter().map(|(l, m)| (l.clone(), m)).collect();
        let sweep: Vec<_> = self
            .sweep
            .iter()
            .map(|(d, m)| (format!("{d} %"), m))
            .collect();
        let mut out = vec![
            self.per_state(
                "Table 1. Tracking RMSE x 10^3 (units of 10^-3 of each state's SI unit: rad, m, rad/s, m/s) per state, disturbance-free".into(),
                tests.clone(),
                |m, i| milli(m.rmse[i]),
            ),
            self.per_state(
                format!(
                    "Table 2. Tracking RMSE x 10^3 of {} when the plant's {} changes by Δa % (controller model unchanged)",
                    self.sweep_test, self.sweep_parameter
                ),
                sweep,
                |m, i| milli(m.rmse[i]),
            ),
            self.per_state(
                "Table 3. Estimation RMSE x 10^3 (units of 10^-3) of the H-infinity Kalman filter".into(),
                tests.clone(),
                |m, i| milli(m.estimation_rmse[i]),
            ),
            self.per_state(
                "Table 4. Convergence time (s) per state (worst over setpoint segments; never = not settled)".into(),
                tests.clone(),
                |m, i| seconds(m.settle_time[i]),
            ),
        ];
        let mut seg_rows = Vec::new();
        for (label, m) in &tests {
            if m.segments.len() > 1 {
                for s in &m.segments {
                    let mut row = vec![format!("{label} from {:.2} s", s.start)];
                    row.extend(s.settle_time.iter().map(|&v| seconds(v)));
                    seg_rows.push(row);
                }
            }
        }
        if !seg_rows.is_empty() {
            out.push(Table {
                caption:
                    "Convergence time (s) per setpoint segment, measured from the setpoint change"
                        .into(),
                header: self.state_header(),
                rows: seg_rows,
            });
        }
        let runs: Vec<_> = self.all_runs().collect();
        out.push(self.per_state(
            "Final tracking error |e_i(t_end)| (SI units)".into(),
            runs.clone(),
            |m, i| format!("{:.2e}", m.final_error[i]),
        ));
        let swing = runs
            .first()
            .map(|(_, m)| m.swing_indices.clone())
            .unwrap_or_default();
        out.push(Table {
            caption: "Peak swing max_t |x_i| of the unactuated coordinates (rad, and degrees)"
                .into(),
            header: std::iter::once(String::new())
                .chain(swing.iter().flat_map(|&i| {
                    let n = name(&self.state_names, i, "x");
                    [format!("max |x{}| ({n}) rad", i + 1), "deg".to_string()]
                }))
                .collect(),
            rows: runs
                .iter()
                .map(|(label, m)| {
                    std::iter::once(label.clone())
                        .chain(
                            m.max_abs_swing.iter().flat_map(|&v| {
                                [format!("{v:.4}"), format!("{:.2}", v.to_degrees())]
                            }),
                        )
                        .collect()
                })
                .collect(),
        });
        out.push(Table {
            caption: "Peak inputs max_t |u_j| and control energy ∫ u'u dt (zero-order hold)".into(),
            header: std::iter::once(String::new())
                .chain(
                    (0..NU)
                        .map(|j| format!("max |u{}| ({})", j + 1, name(&self.input_names, j, "u"))),
                )
                .chain(std::iter::once("energy".to_string()))
                .collect(),
            rows: runs
                .iter()
                .map(|(label, m)| {
                    std::iter::once(label.clone())
                        .chain(m.max_abs_input.iter().map(|v| format!("{v:.4}")))
                        .chain(std::iter::once(format!("{:.4}", m.control_energy)))
                        .collect()
                })
                .collect(),
        });
        if let Some(table) = law_stats_table(&runs) {
            out.push(table);
        }
        Ok(out)
    }

    /// The "Definitions" section, with the settle parameters actually used.
    pub fn definitions(&self) -> String {
        let s = &self.settle;
        let floor = if s.abs_tol_per_state.is_empty() {
            format!("{}", s.abs_tol)
        } else {
            format!("{:?} (per state)", s.abs_tol_per_state)
        };
        format!(
            "## Definitions\n\n\
             Samples are taken at the controller's sampling instants t_0, ..., t_(N-1); \
             e_i = x_i - x_d,i is the tracking error of state i (real plant state minus setpoint).\n\n\
             - **Tracking RMSE** of state i: sqrt( (1/N) Σ_k e_i(t_k)^2 ), over every sample of the run \
             from t = 0 on (the transient is included). Tables print RMSE x 10^3, i.e. in units of \
             10^-3 of the state's SI unit (rad, m, rad/s, m/s), like the paper's \"RMSE x 10^-3\".\n\
             - **Estimation RMSE** of state i: the same with x_i - x̂_i (real minus filter estimate).\n\
             - **Convergence time** of state i: the run is cut into setpoint segments at every jump \
             of the setpoint x_d (an increment larger than {ja} that exceeds {jr} times both \
             neighbouring increments, so a smoothly moving reference is one segment). In a segment \
             starting at t_s the band is b_i = max({floor}, {frac} · max_segment |e_i|) (a {pct} % band \
             around the setpoint, relative to the segment's largest error, with an absolute floor in \
             the state's unit). The segment's convergence time is t_m - t_s for the first sample t_m \
             after which |e_i| <= b_i at every remaining sample of the segment, provided that \
             remainder lasts at least {hold} s; \"never\" otherwise (in particular if the segment's \
             last sample is outside the band). The run's convergence time is the worst over \
             its segments (\"never\" if any segment never settles).\n\
             - **Final error**: |e_i| at the last sample.\n\
             - **Peak swing**: max_k |x_i(t_k)| over the unactuated coordinates (absolute angle, not error).\n\
             - **Peak input**: max_k |u_j(t_k)| of the applied (clipped) input.\n\
             - **Control energy**: ∫ u'u dt = Σ_(k<N-1) u(t_k)'u(t_k) (t_(k+1) - t_k), exact under the \
             zero-order hold.\n\
             - **Riccati statistics**: solves attempted, failures (the last valid gain was kept), \
             warm-started solves, steps solved at an attenuation level raised above the configured \
             rho (rho backoff), steps that applied a gain not computed at that step (stale gain), \
             mean iterations, worst relative residual ||A'P + PA + Q - PSP|| / (||A'P|| + ||PA|| + \
             ||Q|| + ||PSP||) of an accepted solution. Wall-clock solve times are deliberately not \
             reported in this file, the CSV or the figures, so that identical runs give \
             byte-identical files (the criterion benches in `benches/` measure them).\n",
            hold = s.min_hold,
            ja = s.jump_abs,
            jr = s.jump_ratio,
            frac = s.frac,
            pct = s.frac * 100.0,
        )
    }

    /// The whole `tables.md`: title, tables, definitions.
    pub fn markdown(&self) -> Result<String, ReportError> {
        let mut out = format!("# Simulation study: {}\n\n", self.model);
        for t in self.tables()? {
            out.push_str(&t.to_markdown());
            out.push('\n');
        }
        out.push_str(&self.definitions());
        Ok(out)
    }

    /// The same tables as plain text for the terminal (no definitions).
    pub fn text(&self) -> Result<String, ReportError> {
        let mut out = String::new();
        for t in self.tables()? {
            out.push_str(&t.to_text());
            out.push('\n');
        }
        Ok(out)
    }

    /// Writes [`markdown`](Self::markdown) to `path`, atomically ([`write_atomic`]).
    pub fn write_markdown(&self, path: &Path) -> Result<(), ReportError> {
        let text = self.markdown()?;
        write_atomic(path, text.as_bytes())
    }
}

/// The table of the laws' own statistics ([`Metrics::law_stats`]): the caption is the first
/// run's title, the columns every value any run lists (in order of first appearance), `-`
/// where a run's law has no such value; `None` if no run lists any.
fn law_stats_table<const NX: usize, const NU: usize>(
    runs: &[(String, &Metrics<NX, NU>)],
) -> Option<Table> {
    let mut columns: Vec<(&'static str, &'static str)> = Vec::new();
    for (_, m) in runs {
        for s in &m.law_stats.values {
            if !columns.iter().any(|(key, _)| *key == s.key) {
                columns.push((s.key, s.label));
            }
        }
    }
    if columns.is_empty() {
        return None;
    }
    let caption = runs
        .iter()
        .map(|(_, m)| m.law_stats.title)
        .find(|t| !t.is_empty())
        .unwrap_or("Law statistics");
    Some(Table {
        caption: caption.into(),
        header: std::iter::once(String::new())
            .chain(columns.iter().map(|(_, label)| label.to_string()))
            .collect(),
        rows: runs
            .iter()
            .map(|(label, m)| {
                std::iter::once(label.clone())
                    .chain(columns.iter().map(|(key, _)| {
                        m.law_stats
                            .get(key)
                            .map_or("-".to_string(), |v| v.to_string())
                    }))
                    .collect()
            })
            .collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::Table;

    fn table() -> Table {
        Table {
            caption: "T".into(),
            header: vec!["".into(), "a|b".into(), "long header".into()],
            rows: vec![
                vec!["test1".into(), "1.0".into(), "2".into()],
                vec!["test10".into(), "-12.25".into(), "never".into()],
            ],
        }
    }

    #[test]
    fn markdown_escapes_pipes_and_aligns_numbers_right() {
        let md = table().to_markdown();
        let lines: Vec<&str> = md.lines().collect();
        assert_eq!(lines[0], "**T**");
        assert_eq!(lines[2], "|  | a\\|b | long header |");
        assert_eq!(lines[3], "| :--- | ---: | ---: |");
        assert_eq!(lines[5], "| test10 | -12.25 | never |");
    }

    #[test]
    fn text_columns_line_up() {
        let text = table().to_text();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[2].len(), lines[3].len());
        assert_eq!(lines[3], "test1      1.0            2");
        assert_eq!(lines[4], "test10  -12.25        never");
        assert!(lines[2].chars().all(|c| c == '-'));
    }
}
