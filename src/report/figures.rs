//! SVG figures of one run in the style of the paper's Figs. 3-18.
//!
//! Per run: (a) the first half of the states and (b) the second half (x1-x4 and x5-x8 for the
//! tower crane), one small panel per state with the setpoint in red, the real value in blue and
//! the filter estimate in green; (c) the inputs; (d) the tracking errors of the position states
//! (even 0-based indices of the interleaved state: e1, e3, e5, e7). Time in s on every x axis,
//! the state's name on the y axis. Text is written as SVG `<text>`, so no fonts are needed.

use std::path::{Path, PathBuf};

use plotters::prelude::*;

use super::error::ReportError;
use super::publish::{prepare_dir, write_atomic};
use super::validate::{input_label, state_label, validate};
use crane_runtime::simulate::Trajectory;

/// Figure layout and resolution.
#[derive(Clone, Debug, PartialEq)]
pub struct FigureParams {
    /// Width of a figure, px (default 900).
    pub width: u32,
    /// Height of one row of panels, px (default 260).
    pub row_height: u32,
    /// Panels per row (default 2; a single panel always fills the row).
    pub columns: usize,
    /// At most this many points per curve; longer runs keep each bucket's min and max
    /// (default 1500), so peaks survive the thinning.
    pub max_points: usize,
}

impl Default for FigureParams {
    fn default() -> Self {
        Self {
            width: 900,
            row_height: 260,
            columns: 2,
            max_points: 1500,
        }
    }
}

/// One curve of a panel.
struct Curve {
    points: Vec<(f64, f64)>,
    color: RGBColor,
}

/// One small plot: a title, a y-axis label and its curves.
struct Panel {
    title: String,
    y_label: String,
    curves: Vec<Curve>,
}

/// Keeps the first/last point and, per bucket of `stride` samples, its min and max in time order.
fn thin(t: &[f64], y: impl Fn(usize) -> f64, max_points: usize) -> Vec<(f64, f64)> {
    let n = t.len();
    let stride = n.div_ceil(max_points.max(2) / 2).max(1);
    if stride <= 1 {
        return (0..n).map(|k| (t[k], y(k))).collect();
    }
    // Indices are non-decreasing: first sample, each bucket's (min, max) in time order, last.
    let mut idx = Vec::with_capacity(2 * n / stride + 4);
    idx.push(0);
    for start in (0..n).step_by(stride) {
        let end = (start + stride).min(n);
        let (mut lo, mut hi) = (start, start);
        for k in start..end {
            if y(k) < y(lo) {
                lo = k;
            }
            if y(k) > y(hi) {
                hi = k;
            }
        }
        idx.push(lo.min(hi));
        idx.push(lo.max(hi));
    }
    idx.push(n - 1);
    idx.dedup();
    idx.into_iter().map(|k| (t[k], y(k))).collect()
}

fn plot_err<E: std::error::Error + Send + Sync>(e: DrawingAreaErrorKind<E>) -> ReportError {
    ReportError::Plot(e.to_string())
}

/// Renders a grid of panels under a title into an SVG string.
fn render(title: &str, panels: &[Panel], p: &FigureParams) -> Result<String, ReportError> {
    if p.width < 100 || p.row_height < 80 || p.columns == 0 {
        return Err(ReportError::BadParameter(format!(
            "figure size {}x{} px with {} columns is too small",
            p.width, p.row_height, p.columns
        )));
    }
    let cols = p.columns.min(panels.len()).max(1);
    let rows = panels.len().div_ceil(cols).max(1);
    let title_height = 30;
    let height = p.row_height * rows as u32 + title_height;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (p.width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_err)?;
        let (top, body) = root.split_vertically(title_height);
        top.titled(title, ("sans-serif", 16)).map_err(plot_err)?;
        let areas = body.split_evenly((rows, cols));
        for (panel, area) in panels.iter().zip(areas.iter()) {
            draw_panel(panel, area)?;
        }
        root.present().map_err(plot_err)?;
    }
    Ok(svg)
}

/// Tick label with as many decimals as the axis span needs, and never `-0`.
fn tick(v: f64, span: f64) -> String {
    if span > 0.0 && span < 1e-3 {
        return format!("{v:.2e}");
    }
    let decimals = if span > 0.0 {
        (1.0 - span.log10().floor()).clamp(0.0, 6.0) as usize
    } else {
        2
    };
    let s = format!("{v:.decimals$}");
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
        s[1..].to_string()
    } else {
        s
    }
}

fn draw_panel(
    panel: &Panel,
    area: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
) -> Result<(), ReportError> {
    let all = panel.curves.iter().flat_map(|c| c.points.iter());
    let (mut t0, mut t1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(t, y) in all {
        t0 = t0.min(t);
        t1 = t1.max(t);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if t1 <= t0 {
        t1 = t0 + 1.0;
    }
    let span = y1 - y0;
    let pad = if span > 1e-12 * y0.abs().max(y1.abs()) && span > 0.0 {
        0.05 * span
    } else {
        (0.1 * y0.abs()).max(1e-3)
    };
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, ("sans-serif", 13))
        .margin(6)
        .margin_right(18)
        .x_label_area_size(32)
        .y_label_area_size(58)
        .build_cartesian_2d(t0..t1, (y0 - pad)..(y1 + pad))
        .map_err(plot_err)?;
    let y_span = y1 - y0 + 2.0 * pad;
    let t_span = t1 - t0;
    let y_fmt = move |v: &f64| tick(*v, y_span);
    let t_fmt = move |v: &f64| tick(*v, t_span);
    chart
        .configure_mesh()
        .x_desc("t [s]")
        .y_desc(panel.y_label.as_str())
        .x_labels(6)
        .y_labels(5)
        .max_light_lines(0)
        .bold_line_style(RGBColor(225, 225, 225))
        .label_style(("sans-serif", 11))
        .x_label_formatter(&t_fmt)
        .y_label_formatter(&y_fmt)
        .draw()
        .map_err(plot_err)?;
    for c in &panel.curves {
        chart
            .draw_series(LineSeries::new(
                c.points.iter().copied(),
                c.color.stroke_width(1),
            ))
            .map_err(plot_err)?;
    }
    Ok(())
}

/// Setpoint red, real blue, estimate green (paper Section 6).
const SETPOINT: RGBColor = RGBColor(220, 30, 30);
const REAL: RGBColor = RGBColor(30, 60, 220);
const ESTIMATE: RGBColor = RGBColor(20, 160, 40);

/// Panels of the given states: setpoint, real, estimate (three curves each).
fn state_panels<const NX: usize, const NU: usize>(
    traj: &Trajectory<NX, NU>,
    states: &[usize],
    p: &FigureParams,
) -> Vec<Panel> {
    states
        .iter()
        .map(|&i| {
            let curve = |y: &dyn Fn(usize) -> f64, color| Curve {
                points: thin(&traj.t, y, p.max_points),
                color,
            };
            let name = state_label(traj, i);
            Panel {
                title: format!("x{}: {name}", i + 1),
                y_label: name,
                // The noisy estimate goes underneath, the real value on top of the setpoint.
                curves: vec![
                    curve(&|k| traj.x_hat[k][i], ESTIMATE),
                    curve(&|k| traj.x_d[k][i], SETPOINT),
                    curve(&|k| traj.x[k][i], REAL),
                ],
            }
        })
        .collect()
}

/// SVG of the states in `states` (0-based), one panel each, setpoint/real/estimate.
pub fn states_svg<const NX: usize, const NU: usize>(
    traj: &Trajectory<NX, NU>,
    states: &[usize],
    p: &FigureParams,
) -> Result<String, ReportError> {
    validate(traj)?;
    if let Some(&index) = states.iter().find(|&&i| i >= NX) {
        return Err(ReportError::IndexOutOfRange { index, len: NX });
    }
    let (a, b) = (states.first(), states.last());
    let range = match (a, b) {
        (Some(a), Some(b)) => format!("x{}-x{}", a + 1, b + 1),
        _ => "none".into(),
    };
    let title = format!(
        "{} {}: states {range} (red: setpoint, blue: real, green: estimate)",
        traj.model, traj.test
    );
    render(&title, &state_panels(traj, states, p), p)
}

/// SVG of the inputs, one panel (one blue curve) per input.
pub fn inputs_svg<const NX: usize, const NU: usize>(
    traj: &Trajectory<NX, NU>,
    p: &FigureParams,
) -> Result<String, ReportError> {
    validate(traj)?;
    let panels: Vec<Panel> = (0..NU)
        .map(|j| {
            let name = input_label(traj, j);
            Panel {
                title: format!("u{}: {name}", j + 1),
                y_label: name,
                curves: vec![Curve {
                    points: thin(&traj.t, |k| traj.u[k][j], p.max_points),
                    color: REAL,
                }],
            }
        })
        .collect();
    let title = format!("{} {}: control inputs", traj.model, traj.test);
    render(&title, &panels, p)
}

/// SVG of the tracking errors `e_i = x_i - x_d_i` of the position states (even indices).
pub fn errors_svg<const NX: usize, const NU: usize>(
    traj: &Trajectory<NX, NU>,
    p: &FigureParams,
) -> Result<String, ReportError> {
    validate(traj)?;
    let panels: Vec<Panel> = (0..NX)
        .step_by(2)
        .map(|i| {
            let name = state_label(traj, i);
            Panel {
                title: format!("e{} = x{} - x{}d ({name})", i + 1, i + 1, i + 1),
                y_label: format!("e{}", i + 1),
                curves: vec![Curve {
                    points: thin(&traj.t, |k| traj.x[k][i] - traj.x_d[k][i], p.max_points),
                    color: REAL,
                }],
            }
        })
        .collect();
    let title = format!(
        "{} {}: tracking errors of the positions",
        traj.model, traj.test
    );
    render(&title, &panels, p)
}

/// The four figures of a run as `(file name, SVG text)`: `<stem>_states_a.svg` (first
/// `ceil(NX/2)` states), `<stem>_states_b.svg` (the rest, if any), `<stem>_inputs.svg`,
/// `<stem>_errors.svg`.
pub fn figure_svgs<const NX: usize, const NU: usize>(
    traj: &Trajectory<NX, NU>,
    stem: &str,
    p: &FigureParams,
) -> Result<Vec<(String, String)>, ReportError> {
    validate(traj)?;
    let half = NX.div_ceil(2);
    let first: Vec<usize> = (0..half).collect();
    let second: Vec<usize> = (half..NX).collect();
    let mut figures = vec![("states_a", states_svg(traj, &first, p)?)];
    if !second.is_empty() {
        figures.push(("states_b", states_svg(traj, &second, p)?));
    }
    figures.push(("inputs", inputs_svg(traj, p)?));
    figures.push(("errors", errors_svg(traj, p)?));
    Ok(figures
        .into_iter()
        .map(|(kind, svg)| (format!("{stem}_{kind}.svg"), svg))
        .collect())
}

/// Writes the [`figure_svgs`] of a run into `dir` (checked, and created if missing, by
/// [`prepare_dir`]), each file atomically ([`write_atomic`]); returns their paths.
pub fn write_figures<const NX: usize, const NU: usize>(
    traj: &Trajectory<NX, NU>,
    dir: &Path,
    stem: &str,
    p: &FigureParams,
) -> Result<Vec<PathBuf>, ReportError> {
    let figures = figure_svgs(traj, stem, p)?;
    prepare_dir(dir)?;
    let mut paths = Vec::with_capacity(figures.len());
    for (name, svg) in figures {
        let path = dir.join(name);
        write_atomic(&path, svg.as_bytes())?;
        paths.push(path);
    }
    Ok(paths)
}

#[cfg(test)]
mod tests {
    use super::{thin, tick};

    #[test]
    fn thinning_keeps_ends_and_extremes_in_time_order() {
        let t: Vec<f64> = (0..10_000).map(|k| k as f64).collect();
        let y = |k: usize| {
            if k == 4321 {
                5.0
            } else if k == 777 {
                -3.0
            } else {
                (k as f64).sin()
            }
        };
        let pts = thin(&t, y, 500);
        assert!(pts.len() <= 502, "{}", pts.len());
        assert_eq!(pts.first().unwrap().0, 0.0);
        assert_eq!(pts.last().unwrap().0, 9999.0);
        assert!(pts.contains(&(4321.0, 5.0)) && pts.contains(&(777.0, -3.0)));
        assert!(pts.windows(2).all(|w| w[0].0 < w[1].0));
        // Short series are kept whole.
        assert_eq!(thin(&t[..100], y, 500).len(), 100);
    }

    #[test]
    fn ticks_have_enough_decimals_and_no_negative_zero() {
        assert_eq!(tick(-0.0001, 0.6), "0.00");
        assert_eq!(tick(0.25, 0.6), "0.25");
        assert_eq!(tick(20.0, 30.0), "20");
        assert_eq!(tick(1.5, 5.0), "1.5");
        assert_eq!(tick(2e-6, 1e-5), "2.00e-6");
    }
}
