//! SVG figures of one run in the style of the paper's Figs. 3-18.
//!
//! Per run: (a) the first half of the states and (b) the second half (x1-x4 and x5-x8 for the
//! tower crane), one small panel per state with the setpoint in red, the real value in blue and
//! the filter estimate in green; (c) the inputs; (d) the tracking errors of the position states
//! (even 0-based indices of the interleaved state: e1, e3, e5, e7). Time in s on every x axis,
//! the state's name and unit on the y axis ([`FigureParams::for_model`]). Text is written as
//! SVG `<text>`, so no fonts are needed.
//!
//! The time axis can be fitted to the motion ([`FigureParams::fit_time`], [`motion_end`]): it
//! ends at 1.5 times the last instant at which a coordinate was still moving or the setpoint
//! changed, at least [`MIN_SPAN`] seconds and never past the run.
//!
//! [`compare_svg`] overlays several runs of one test (one per control law): one panel per
//! generalized coordinate with its unit, every law in its own colour, dash pattern and marker,
//! the y-range set by the laws that converged, and a diverged law clipped and marked.

use std::path::{Path, PathBuf};

use plotters::prelude::*;

use super::error::ReportError;
use super::metrics::{Metrics, MetricsParams};
use super::publish::{prepare_dir, write_atomic};
use super::validate::{input_label, state_label, validate};
use crane_runtime::model::ModelInfo;
use crane_runtime::simulate::{Divergence, DivergenceReason, Trajectory};

/// The shortest fitted time axis, seconds (shorter runs show whole).
pub const MIN_SPAN: f64 = 3.0;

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
    /// Unit of each state, shown on its y axis as `name [unit]` (empty, the default: none).
    pub state_units: Vec<String>,
    /// Unit of each input (empty, the default: none).
    pub input_units: Vec<String>,
    /// End the time axis where the motion has ended ([`motion_end`]) instead of at the end of
    /// the run (default false; true in [`FigureParams::for_model`]).
    pub fit_time: bool,
}

impl Default for FigureParams {
    fn default() -> Self {
        Self {
            width: 900,
            row_height: 260,
            columns: 2,
            max_points: 1500,
            state_units: Vec::new(),
            input_units: Vec::new(),
            fit_time: false,
        }
    }
}

impl FigureParams {
    /// The default layout with the units of `info` (a coordinate's unit for it, `unit/s` for
    /// its rate) and the time axis fitted to the motion.
    pub fn for_model(info: &ModelInfo) -> Self {
        Self {
            state_units: state_units(info),
            input_units: info.inputs.iter().map(|u| u.unit.to_string()).collect(),
            fit_time: true,
            ..Self::default()
        }
    }

    fn state_label(&self, name: String, i: usize) -> String {
        with_unit(name, self.state_units.get(i))
    }

    fn input_label(&self, name: String, j: usize) -> String {
        with_unit(name, self.input_units.get(j))
    }
}

/// The unit of every state of the interleaved `x = [q1, q1', ...]`: `unit`, `unit/s`.
pub fn state_units(info: &ModelInfo) -> Vec<String> {
    info.coordinates
        .iter()
        .flat_map(|c| [c.unit.to_string(), rate_unit(c.unit)])
        .collect()
}

fn rate_unit(unit: &str) -> String {
    if unit.is_empty() {
        "1/s".into()
    } else if unit.contains(' ') {
        format!("({unit})/s")
    } else {
        format!("{unit}/s")
    }
}

fn with_unit(name: String, unit: Option<&String>) -> String {
    match unit {
        Some(u) if !u.is_empty() => format!("{name} [{u}]"),
        _ => name,
    }
}

/// The last instant at which `traj` was still moving: the latest of the last time a
/// generalized coordinate (the even states) lay outside its band around its final value
/// (5 % of its largest deviation from it, at least 1e-3 in its unit) and the last time the
/// setpoint changed. `t[0]` for a run at rest throughout.
pub fn motion_end<const NX: usize, const NU: usize>(traj: &Trajectory<NX, NU>) -> f64 {
    let n = traj.t.len();
    let Some(&t0) = traj.t.first() else {
        return 0.0;
    };
    let mut end = t0;
    for i in (0..NX).step_by(2) {
        let last = traj.x[n - 1][i];
        let peak = traj
            .x
            .iter()
            .fold(0.0_f64, |m, x| m.max((x[i] - last).abs()));
        let band = (0.05 * peak).max(1e-3);
        if let Some(k) = traj.x.iter().rposition(|x| (x[i] - last).abs() > band) {
            end = end.max(traj.t[(k + 1).min(n - 1)]);
        }
    }
    if let Some(k) = (1..n)
        .rev()
        .find(|&k| (0..NX).any(|i| (traj.x_d[k][i] - traj.x_d[k - 1][i]).abs() > 1e-12))
    {
        end = end.max(traj.t[k]);
    }
    end
}

/// End of a fitted time axis that starts at `t0`, runs to `t_last` and shows motion up to
/// `moving`: `t0 + 1.5 (moving - t0)`, at least [`MIN_SPAN`], at most `t_last`.
pub fn fitted_end(t0: f64, t_last: f64, moving: f64) -> f64 {
    (t0 + 1.5 * (moving - t0)).max(t0 + MIN_SPAN).min(t_last)
}

/// The samples `0..n` of `traj` that the figures show.
fn shown<const NX: usize, const NU: usize>(traj: &Trajectory<NX, NU>, p: &FigureParams) -> usize {
    let n = traj.t.len();
    if !p.fit_time || n == 0 {
        return n;
    }
    let end = fitted_end(traj.t[0], traj.t[n - 1], motion_end(traj));
    traj.t.partition_point(|&t| t <= end + 1e-9).max(1)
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
    // A tick at rounding distance from zero is zero.
    let v = if v.abs() < 1e-9 * span { 0.0 } else { v };
    if span > 0.0 && span < 1e-3 {
        if v == 0.0 {
            return "0".into();
        }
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
    let t = &traj.t[..shown(traj, p)];
    states
        .iter()
        .map(|&i| {
            let curve = |y: &dyn Fn(usize) -> f64, color| Curve {
                points: thin(t, y, p.max_points),
                color,
            };
            let name = state_label(traj, i);
            Panel {
                title: format!("x{}: {name}", i + 1),
                y_label: p.state_label(name, i),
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
    let t = &traj.t[..shown(traj, p)];
    let panels: Vec<Panel> = (0..NU)
        .map(|j| {
            let name = input_label(traj, j);
            Panel {
                title: format!("u{}: {name}", j + 1),
                y_label: p.input_label(name, j),
                curves: vec![Curve {
                    points: thin(t, |k| traj.u[k][j], p.max_points),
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
    let t = &traj.t[..shown(traj, p)];
    let panels: Vec<Panel> = (0..NX)
        .step_by(2)
        .map(|i| {
            let name = state_label(traj, i);
            Panel {
                title: format!("e{} = x{} - x{}d ({name})", i + 1, i + 1, i + 1),
                y_label: p.state_label(format!("e{}", i + 1), i),
                curves: vec![Curve {
                    points: thin(t, |k| traj.x[k][i] - traj.x_d[k][i], p.max_points),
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

/// How one law's curve is drawn: colour (Okabe-Ito, told apart by colour-blind readers too),
/// dash pattern (`(on, off)` px, `None` solid), marker and width.
#[derive(Clone, Copy, Debug)]
struct LineStyle {
    color: RGBColor,
    dash: Option<(u32, u32)>,
    marker: Marker,
    width: u32,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Marker {
    None,
    Circle,
    Triangle,
    Square,
    Cross,
}

/// The styles of the overlaid laws, in order: solid, dashed, dotted, solid with circles,
/// dashed with triangles, dotted with squares; then again with crosses.
const LAW_STYLES: [LineStyle; 6] = [
    LineStyle {
        color: RGBColor(0, 114, 178),
        dash: None,
        marker: Marker::None,
        width: 2,
    },
    LineStyle {
        color: RGBColor(213, 94, 0),
        dash: Some((9, 5)),
        marker: Marker::None,
        width: 2,
    },
    LineStyle {
        color: RGBColor(0, 158, 115),
        dash: Some((2, 4)),
        marker: Marker::None,
        width: 2,
    },
    LineStyle {
        color: RGBColor(204, 121, 167),
        dash: None,
        marker: Marker::Circle,
        width: 1,
    },
    LineStyle {
        color: RGBColor(230, 159, 0),
        dash: Some((9, 5)),
        marker: Marker::Triangle,
        width: 1,
    },
    LineStyle {
        color: RGBColor(86, 180, 233),
        dash: Some((2, 4)),
        marker: Marker::Square,
        width: 1,
    },
];

fn law_style(i: usize) -> LineStyle {
    let mut s = LAW_STYLES[i % LAW_STYLES.len()];
    if i >= LAW_STYLES.len() {
        s.marker = Marker::Cross;
    }
    s
}

/// Grey, dashed: the setpoint under the laws.
const SETPOINT_GREY: RGBColor = RGBColor(110, 110, 110);

/// A short sentence on a divergence: `diverged at t = 3.42 s (phi left its range)`.
pub fn divergence_note(info: &ModelInfo, d: &Divergence) -> String {
    let why = match d.reason {
        DivergenceReason::LeftRange { coordinate, .. } => info
            .coordinates
            .get(coordinate)
            .map(|c| format!(" ({} left its range)", c.name)),
        DivergenceReason::ErrorBound { state, .. } => info
            .states
            .get(state)
            .map(|s| format!(" (error of {s} beyond its bound)")),
    };
    format!("diverged at t = {:.2} s{}", d.t, why.unwrap_or_default())
}

/// The pieces of `points` inside `lo <= y <= hi`, cut at the crossings (interpolated).
fn clip(points: &[(f64, f64)], lo: f64, hi: f64) -> Vec<Vec<(f64, f64)>> {
    let inside = |y: f64| (lo..=hi).contains(&y);
    let at = |a: (f64, f64), b: (f64, f64), edge: f64| {
        let s = (edge - a.1) / (b.1 - a.1);
        (a.0 + s * (b.0 - a.0), edge)
    };
    let edge_of = |y: f64| if y > hi { hi } else { lo };
    let mut pieces = Vec::new();
    let mut piece: Vec<(f64, f64)> = Vec::new();
    for (k, &p) in points.iter().enumerate() {
        let prev = k.checked_sub(1).map(|j| points[j]);
        match (prev, inside(p.1)) {
            (None, true) => piece.push(p),
            (None, false) => {}
            (Some(a), true) if inside(a.1) => piece.push(p),
            (Some(a), true) => {
                piece.push(at(a, p, edge_of(a.1)));
                piece.push(p);
            }
            (Some(a), false) if inside(a.1) => {
                piece.push(at(a, p, edge_of(p.1)));
                pieces.push(std::mem::take(&mut piece));
            }
            (Some(a), false) => {
                // Both outside: the segment may still cross the band from one edge to the other.
                if (a.1 > hi && p.1 < lo) || (a.1 < lo && p.1 > hi) {
                    pieces.push(vec![at(a, p, edge_of(a.1)), at(a, p, edge_of(p.1))]);
                }
            }
        }
    }
    if !piece.is_empty() {
        pieces.push(piece);
    }
    pieces.retain(|p| p.len() > 1);
    pieces
}

/// `y` of the polyline `points` (increasing in x) at `x`, `None` outside it.
fn value_at(points: &[(f64, f64)], x: f64) -> Option<f64> {
    let k = points.partition_point(|p| p.0 < x);
    match (k.checked_sub(1).map(|j| points[j]), points.get(k)) {
        (_, Some(b)) if b.0 == x => Some(b.1),
        (Some(a), Some(b)) => Some(a.1 + (x - a.0) / (b.0 - a.0) * (b.1 - a.1)),
        _ => None,
    }
}

type Area<'a> = DrawingArea<SVGBackend<'a>, plotters::coord::Shift>;

/// Draws the marker `m` centred on pixel `c`.
fn draw_marker(
    area: &Area<'_>,
    m: Marker,
    c: (i32, i32),
    color: RGBColor,
) -> Result<(), ReportError> {
    let s = 4;
    let style = color.stroke_width(1);
    match m {
        Marker::None => Ok(()),
        Marker::Circle => area.draw(&Circle::new(c, s, style)),
        Marker::Square => area.draw(&Rectangle::new(
            [(c.0 - s, c.1 - s), (c.0 + s, c.1 + s)],
            style,
        )),
        Marker::Triangle => area.draw(&PathElement::new(
            vec![
                (c.0, c.1 - s - 1),
                (c.0 + s + 1, c.1 + s),
                (c.0 - s - 1, c.1 + s),
                (c.0, c.1 - s - 1),
            ],
            style,
        )),
        Marker::Cross => {
            area.draw(&PathElement::new(
                vec![(c.0 - s, c.1 - s), (c.0 + s, c.1 + s)],
                style,
            ))
            .map_err(plot_err)?;
            area.draw(&PathElement::new(
                vec![(c.0 - s, c.1 + s), (c.0 + s, c.1 - s)],
                style,
            ))
        }
    }
    .map_err(plot_err)
}

/// One run of a comparison, as drawn.
struct LawLine {
    label: String,
    style: LineStyle,
    converged: bool,
    divergence: Option<Divergence>,
    note: String,
}

/// The overlay of several runs of one test (`runs`: label and trajectory, e.g. one per control
/// law), as SVG text: one panel per generalized coordinate of `info`, `name [unit]` on its y
/// axis, the setpoint (of the longest run) in grey dashes, every run in its own colour, dash
/// pattern and marker, and a legend with each run's outcome (settle time, never settled, or
/// when it diverged).
///
/// The time axis ends at [`fitted_end`] of the latest [`motion_end`] of the runs that
/// converged (settled without diverging; all runs if none did). The y-range of each panel is
/// that of the converged runs and the setpoint over the axis; other runs are clipped to it,
/// and a diverged run is marked with a cross and `diverged at t = ...` where it stopped.
pub fn compare_svg<const NX: usize, const NU: usize>(
    info: &ModelInfo,
    title: &str,
    runs: &[(&str, &Trajectory<NX, NU>)],
    p: &FigureParams,
) -> Result<String, ReportError> {
    if runs.is_empty() {
        return Err(ReportError::Empty);
    }
    if info.states.len() != NX {
        return Err(ReportError::Inconsistent(format!(
            "the model {} has {} states, the runs {NX}",
            info.name,
            info.states.len()
        )));
    }
    if p.width < 300 || p.row_height < 120 || p.columns == 0 {
        return Err(ReportError::BadParameter(format!(
            "figure size {}x{} px with {} columns is too small for a comparison",
            p.width, p.row_height, p.columns
        )));
    }
    let metrics = MetricsParams::for_model(info);
    let mut lines = Vec::with_capacity(runs.len());
    for (i, (label, traj)) in runs.iter().enumerate() {
        let m = Metrics::compute(traj, &metrics)?;
        let settle = m.convergence_time();
        let converged = traj.divergence.is_none() && settle.is_some();
        let note = match (&traj.divergence, settle) {
            (Some(d), _) => divergence_note(info, d),
            (None, Some(s)) => format!("settled in {s:.2} s"),
            (None, None) => "never settled".into(),
        };
        lines.push(LawLine {
            label: label.to_string(),
            style: law_style(i),
            converged,
            divergence: traj.divergence,
            note,
        });
    }
    // The setpoint of the longest run (the runs of one test share it).
    let longest = runs
        .iter()
        .max_by_key(|(_, t)| t.t.len())
        .map(|(_, t)| *t)
        .ok_or(ReportError::Empty)?;
    let t0 = longest.t[0];
    let t_last = longest.t[longest.t.len() - 1];
    let ranged: Vec<bool> = if lines.iter().any(|l| l.converged) {
        lines.iter().map(|l| l.converged).collect()
    } else if lines.iter().any(|l| l.divergence.is_none()) {
        lines.iter().map(|l| l.divergence.is_none()).collect()
    } else {
        vec![true; lines.len()]
    };
    let moving = runs
        .iter()
        .zip(&ranged)
        .filter(|(_, &r)| r)
        .map(|((_, t), _)| motion_end(t))
        .fold(t0, f64::max);
    let t_end = if p.fit_time {
        fitted_end(t0, t_last, moving)
    } else {
        t_last
    };

    let coords: Vec<usize> = (0..info.coordinates.len()).map(|j| 2 * j).collect();
    let cols = p.columns.min(coords.len()).max(1);
    let rows = coords.len().div_ceil(cols).max(1);
    let title_height = 30;
    // One entry per law and one for the setpoint, two to a row.
    let legend_rows = (lines.len() + 1).div_ceil(2) as u32;
    let legend_height = 22 * legend_rows + 10;
    let height = title_height + legend_height + p.row_height * rows as u32;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (p.width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_err)?;
        let (top, rest) = root.split_vertically(title_height);
        top.titled(title, ("sans-serif", 16)).map_err(plot_err)?;
        let (legend, body) = rest.split_vertically(legend_height);
        draw_legend(&legend, &lines, p.width)?;
        let areas = body.split_evenly((rows, cols));
        for (&i, area) in coords.iter().zip(areas.iter()) {
            let c = &info.coordinates[i / 2];
            let panel = ComparePanel {
                title: format!("{}: {}", c.name, c.doc),
                y_label: with_unit(c.name.to_string(), Some(&c.unit.to_string())),
                state: i,
                t: (t0, t_end),
            };
            draw_compare_panel(area, &panel, runs, &lines, &ranged, longest, p)?;
        }
        root.present().map_err(plot_err)?;
    }
    Ok(svg)
}

struct ComparePanel {
    title: String,
    y_label: String,
    state: usize,
    t: (f64, f64),
}

fn draw_legend(area: &Area<'_>, lines: &[LawLine], width: u32) -> Result<(), ReportError> {
    let col_w = (width as i32 - 20) / 2;
    let mut items: Vec<(String, Option<LineStyle>)> = lines
        .iter()
        .map(|l| (format!("{}: {}", l.label, l.note), Some(l.style)))
        .collect();
    if !items.len().is_multiple_of(2) {
        items.push(("setpoint".into(), None));
    }
    for (k, (text, style)) in items.iter().enumerate() {
        let x = 20 + (k as i32 % 2) * col_w;
        let y = 12 + (k as i32 / 2) * 22;
        let (color, dash, marker, w) = match style {
            Some(s) => (s.color, s.dash, s.marker, s.width),
            None => (SETPOINT_GREY, Some((6, 4)), Marker::None, 1),
        };
        let seg = dashes(&[(x, y), (x + 44, y)], dash);
        for piece in seg {
            area.draw(&PathElement::new(piece, color.stroke_width(w)))
                .map_err(plot_err)?;
        }
        draw_marker(area, marker, (x + 22, y), color)?;
        area.draw(&Text::new(
            text.clone(),
            (x + 52, y - 7),
            ("sans-serif", 13).into_font().color(&BLACK),
        ))
        .map_err(plot_err)?;
    }
    if lines.len().is_multiple_of(2) {
        // The setpoint's entry on a row of its own.
        let x = 20;
        let y = 12 + (lines.len() as i32 / 2) * 22;
        if y < area.dim_in_pixel().1 as i32 {
            for piece in dashes(&[(x, y), (x + 44, y)], Some((6, 4))) {
                area.draw(&PathElement::new(piece, SETPOINT_GREY.stroke_width(1)))
                    .map_err(plot_err)?;
            }
            area.draw(&Text::new(
                "setpoint".to_string(),
                (x + 52, y - 7),
                ("sans-serif", 13).into_font().color(&BLACK),
            ))
            .map_err(plot_err)?;
        }
    }
    Ok(())
}

/// A pixel polyline cut into dashes `(on, off)`; the whole line if `dash` is `None`.
fn dashes(points: &[(i32, i32)], dash: Option<(u32, u32)>) -> Vec<Vec<(i32, i32)>> {
    let Some((on, off)) = dash else {
        return vec![points.to_vec()];
    };
    let (on, off) = (f64::from(on.max(1)), f64::from(off));
    let mut out = Vec::new();
    let mut cur: Vec<(i32, i32)> = Vec::new();
    let mut phase = 0.0; // distance into the current on+off period
    for w in points.windows(2) {
        let (a, b) = (
            (f64::from(w[0].0), f64::from(w[0].1)),
            (f64::from(w[1].0), f64::from(w[1].1)),
        );
        let len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
        let at = |s: f64| {
            let f = if len > 0.0 { s / len } else { 0.0 };
            (
                (a.0 + f * (b.0 - a.0)).round() as i32,
                (a.1 + f * (b.1 - a.1)).round() as i32,
            )
        };
        let mut s = 0.0;
        while s < len {
            let drawing = phase < on;
            let left = if drawing {
                on - phase
            } else {
                on + off - phase
            };
            let step = left.min(len - s);
            if drawing {
                if cur.is_empty() {
                    cur.push(at(s));
                }
                cur.push(at(s + step));
            }
            s += step;
            phase += step;
            if phase >= on && drawing && cur.len() > 1 {
                out.push(std::mem::take(&mut cur));
            }
            if phase >= on + off {
                phase = 0.0;
            }
        }
    }
    if cur.len() > 1 {
        out.push(cur);
    }
    out
}

fn draw_compare_panel<const NX: usize, const NU: usize>(
    area: &Area<'_>,
    panel: &ComparePanel,
    runs: &[(&str, &Trajectory<NX, NU>)],
    lines: &[LawLine],
    ranged: &[bool],
    setpoint: &Trajectory<NX, NU>,
    p: &FigureParams,
) -> Result<(), ReportError> {
    let (t0, t1) = panel.t;
    let i = panel.state;
    let visible = |traj: &Trajectory<NX, NU>| traj.t.partition_point(|&t| t <= t1 + 1e-9);
    let curve = |traj: &Trajectory<NX, NU>, y: &dyn Fn(usize) -> f64| {
        thin(&traj.t[..visible(traj)], y, p.max_points)
    };
    let sp = curve(setpoint, &|k| setpoint.x_d[k][i]);
    let laws: Vec<Vec<(f64, f64)>> = runs
        .iter()
        .map(|(_, traj)| curve(traj, &|k| traj.x[k][i]))
        .collect();
    let (mut y0, mut y1) = (f64::MAX, f64::MIN);
    for (pts, _) in laws.iter().zip(ranged).filter(|(_, &r)| r) {
        for &(_, y) in pts {
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
    }
    for &(_, y) in &sp {
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    let span = y1 - y0;
    let pad = if span > 1e-9 {
        0.06 * span
    } else {
        (0.1 * y0.abs()).max(1e-3)
    };
    let (lo, hi) = (y0 - pad, y1 + pad);
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, ("sans-serif", 13))
        .margin(6)
        .margin_right(18)
        .x_label_area_size(32)
        .y_label_area_size(62)
        .build_cartesian_2d(t0..t1, lo..hi)
        .map_err(plot_err)?;
    let y_span = hi - lo;
    let t_span = t1 - t0;
    let y_fmt = move |v: &f64| tick(*v, y_span);
    let t_fmt = move |v: &f64| tick(*v, t_span);
    chart
        .configure_mesh()
        .x_desc("t [s]")
        .y_desc(panel.y_label.as_str())
        .x_labels(8)
        .y_labels(5)
        .max_light_lines(0)
        .bold_line_style(RGBColor(225, 225, 225))
        .label_style(("sans-serif", 11))
        .x_label_formatter(&t_fmt)
        .y_label_formatter(&y_fmt)
        .draw()
        .map_err(plot_err)?;
    // Pixel of a data point, relative to the panel (markers and labels are drawn on it).
    let base = area.get_base_pixel();
    let coords = chart.as_coord_spec().clone();
    let px = |t: f64, y: f64| {
        let c = coords.translate(&(t, y));
        (c.0 - base.0, c.1 - base.1)
    };
    chart
        .draw_series(DashedLineSeries::new(
            sp.iter().copied(),
            6,
            4,
            SETPOINT_GREY.stroke_width(1),
        ))
        .map_err(plot_err)?;
    for (k, (pts, line)) in laws.iter().zip(lines).enumerate() {
        let st = line.style;
        let style = st.color.stroke_width(st.width);
        for piece in clip(pts, lo, hi) {
            match st.dash {
                None => chart.draw_series(LineSeries::new(piece, style)).map(|_| ()),
                Some((on, off)) => chart
                    .draw_series(DashedLineSeries::new(piece, on, off, style))
                    .map(|_| ()),
            }
            .map_err(plot_err)?;
        }
        if st.marker != Marker::None {
            // Twelve markers across the axis, shifted per law so that they never coincide.
            let shift = (k as f64 + 0.5) / (lines.len() as f64 + 0.5);
            for m in 0..12 {
                let t = t0 + (m as f64 + shift) * t_span / 12.0;
                if let Some(y) = value_at(pts, t).filter(|y| (lo..=hi).contains(y)) {
                    draw_marker(area, st.marker, px(t, y), st.color)?;
                }
            }
        }
        if let (Some(d), Some(&(tl, yl))) = (&line.divergence, pts.last()) {
            if d.t <= t1 + 1e-9 {
                let c = px(tl, yl.clamp(lo, hi));
                draw_marker(area, Marker::Cross, c, st.color)?;
                let text = format!("{} {}", line.label, divergence_note_short(d));
                // Left of the cross, or right of it where the text would leave the panel.
                let width = 7 * text.len() as i32;
                let x = if c.0 - width - 6 > px(t0, hi).0 {
                    c.0 - width - 6
                } else {
                    c.0 + 8
                };
                let y = if yl >= hi { c.1 + 6 } else { c.1 - 18 };
                area.draw(&Text::new(
                    text,
                    (x, y),
                    ("sans-serif", 12).into_font().color(&st.color),
                ))
                .map_err(plot_err)?;
            }
        }
    }
    Ok(())
}

fn divergence_note_short(d: &Divergence) -> String {
    format!("diverged at t = {:.2} s", d.t)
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
        assert_eq!(tick(3e-20, 1e-5), "0");
        assert_eq!(tick(3e-10, 0.5), "0.00");
    }
}
