//! The replay pages and the comparison figure: the data in a page equal the run's CSV at the
//! page's precision, its named points equal the crane's geometry from the model file computed
//! here independently, the page fetches nothing, and the comparison figure keeps the laws that
//! converged readable when another diverges.

use std::path::{Path, PathBuf};
use std::process::Command;

use crane::registry::find;
use crane::report::{compare_svg, FigureParams};
use crane_runtime::simulate::{Divergence, DivergenceReason, Trajectory};
use serde_json::Value;

fn crane(args: &[&str]) {
    let o = Command::new(env!("CARGO_BIN_EXE_crane"))
        .args(args)
        .output()
        .expect("the crane binary runs");
    assert!(
        o.status.success(),
        "crane {args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

fn sandbox(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("crane-replay-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// The JSON document of a replay page.
fn page_data(html: &str) -> Value {
    let open = r#"<script type="application/json" id="replay-data">"#;
    let start = html.find(open).expect("the page holds its data") + open.len();
    let len = html[start..]
        .find("</script>")
        .expect("the data element ends");
    serde_json::from_str(&html[start..start + len]).expect("the data are JSON")
}

/// The page fetches nothing: no address, no external script, style, image or frame, no
/// request from the script.
fn self_contained(html: &str) {
    for bad in [
        "http://",
        "https://",
        "src=",
        "<link",
        "@import",
        "url(",
        "fetch(",
        "XMLHttpRequest",
        "import(",
        "<iframe",
    ] {
        assert!(!html.contains(bad), "the page contains `{bad}`");
    }
}

/// `(header, rows)` of a CSV file.
fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// `page` is `exact` rounded to six significant digits.
fn same6(page: f64, exact: f64, what: &str) {
    assert!(
        (page - exact).abs() <= 5.000_001e-6 * exact.abs() + 1e-300,
        "{what}: page {page}, csv {exact}"
    );
}

fn close(a: [f64; 3], b: [f64; 3], what: &str) {
    for k in 0..3 {
        assert!(
            (a[k] - b[k]).abs() <= 2e-5,
            "{what}: page {a:?}, geometry {b:?}"
        );
    }
}

fn point(v: &Value) -> [f64; 3] {
    let p = floats(v);
    assert_eq!(p.len(), 3);
    [p[0], p[1], p[2]]
}

/// The overhead crane of `model/overhead_crane.ron` (default parameters, L = 1 m): trolley
/// `(x, y, 0)`, payload `trolley + L (sin th1 cos th2, sin th2, -cos th1 cos th2)`.
fn overhead_geometry(q: &[f64]) -> ([f64; 3], [f64; 3]) {
    let (x, y, th1, th2, l) = (q[0], q[1], q[2], q[3], 1.0);
    (
        [x, y, 0.0],
        [
            x + l * th1.sin() * th2.cos(),
            y + l * th2.sin(),
            -l * th1.cos() * th2.cos(),
        ],
    )
}

#[test]
fn a_simulation_page_holds_the_csv_and_the_cranes_geometry() {
    let dir = sandbox("simulate");
    let out = dir.to_str().unwrap();
    crane(&[
        "simulate", "--model", "overhead", "--test", "2", "--out", out,
    ]);
    let html = std::fs::read_to_string(dir.join("test2.html")).unwrap();
    assert!(html.starts_with("<!DOCTYPE html>"));
    self_contained(&html);
    let d = page_data(&html);
    let (header, rows) = read_csv(&dir.join("test2.csv"));
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let names = [
        "x", "dx", "y", "dy", "theta1", "dtheta1", "theta2", "dtheta2",
    ];
    let xc: Vec<usize> = names.iter().map(|n| col(&format!("x_{n}"))).collect();
    let xdc: Vec<usize> = names.iter().map(|n| col(&format!("x_d_{n}"))).collect();
    let uc = [col("u_Fx"), col("u_Fy")];
    let pts: Vec<&str> = d["points"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p.as_str().unwrap())
        .collect();
    let (trolley, payload) = (
        pts.iter().position(|&p| p == "trolley").unwrap(),
        pts.iter().position(|&p| p == "payload").unwrap(),
    );
    assert_eq!(d["payload"].as_u64(), Some(payload as u64));
    assert_eq!(d["model"], "overhead");
    assert_eq!(d["test"], "test2");
    let units: Vec<&str> = d["coordinates"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["unit"].as_str().unwrap())
        .collect();
    assert_eq!(units, ["m", "m", "rad", "rad"]);

    let runs = d["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 1);
    // Each frame is a row of the CSV; the frames are at most 50 per second and skip no more.
    let check = |t: &[f64], frame_row: &mut dyn FnMut(usize, usize)| {
        let mut row = 0;
        for (f, &tf) in t.iter().enumerate() {
            while (rows[row][0] - tf).abs() > 5.000_001e-6 * rows[row][0].abs() {
                row += 1;
                assert!(row < rows.len(), "frame time {tf} is no CSV time");
            }
            frame_row(f, row);
        }
        assert_eq!(t[0], rows[0][0]);
        same6(*t.last().unwrap(), rows.last().unwrap()[0], "last frame");
        for w in t.windows(2) {
            let dt = w[1] - w[0];
            assert!(dt >= 0.02 - 1e-5 || w[1] == *t.last().unwrap(), "{dt}");
            assert!(dt <= 0.02 + 0.01 + 1e-5, "{dt}");
        }
    };
    let run = &runs[0];
    let t = floats(&run["t"]);
    assert!(t.len() > 100);
    let mut frames = 0;
    check(&t, &mut |f, row| {
        let r = &rows[row];
        same6(t[f], r[0], "t");
        let x = floats(&run["x"][f]);
        for (i, &c) in xc.iter().enumerate() {
            same6(x[i], r[c], &format!("x[{i}] at t = {}", r[0]));
        }
        let u = floats(&run["u"][f]);
        for (j, &c) in uc.iter().enumerate() {
            same6(u[j], r[c], &format!("u[{j}] at t = {}", r[0]));
        }
        let q: Vec<f64> = [0, 2, 4, 6].iter().map(|&i| r[xc[i]]).collect();
        let (tr, pl) = overhead_geometry(&q);
        close(point(&run["points"][f][trolley]), tr, "trolley");
        close(point(&run["points"][f][payload]), pl, "payload");
        frames += 1;
    });
    assert_eq!(frames, t.len());

    let sp = &d["setpoint"];
    let ts = floats(&sp["t"]);
    check(&ts, &mut |f, row| {
        let r = &rows[row];
        let xd = floats(&sp["x_d"][f]);
        for (i, &c) in xdc.iter().enumerate() {
            same6(xd[i], r[c], &format!("x_d[{i}] at t = {}", r[0]));
        }
        let q: Vec<f64> = [0, 2, 4, 6].iter().map(|&i| r[xdc[i]]).collect();
        let (tr, pl) = overhead_geometry(&q);
        close(point(&sp["points"][f][trolley]), tr, "setpoint trolley");
        close(point(&sp["points"][f][payload]), pl, "setpoint payload");
    });
    std::fs::remove_dir_all(&dir).ok();
}

/// The double pendulum of `model/double_pendulum.ron` (defaults L1 = 1 m, L2 = 0.5 m).
fn double_pendulum_payload(q: &[f64]) -> [f64; 3] {
    let (x, th1, th2) = (q[0], q[1], q[2]);
    [
        x + th1.sin() + 0.5 * th2.sin(),
        0.0,
        -th1.cos() - 0.5 * th2.cos(),
    ]
}

#[test]
fn the_comparison_page_holds_every_law_and_its_payload() {
    let dir = sandbox("compare");
    crane(&[
        "compare",
        "--model",
        "double-pendulum",
        "--no-sweep",
        "--out",
        dir.to_str().unwrap(),
    ]);
    let html = std::fs::read_to_string(dir.join("compare_test1.html")).unwrap();
    self_contained(&html);
    let d = page_data(&html);
    let runs = d["runs"].as_array().unwrap();
    let labels: Vec<&str> = runs.iter().map(|r| r["label"].as_str().unwrap()).collect();
    let every: Vec<&str> = crane::study::Law::ALL.iter().map(|l| l.name()).collect();
    assert_eq!(labels, every);
    let payload = d["payload"].as_u64().unwrap() as usize;
    assert_eq!(d["points"][payload], "payload");
    for r in runs {
        let t = floats(&r["t"]);
        for f in (0..t.len()).step_by(37) {
            let x = floats(&r["x"][f]);
            let want = double_pendulum_payload(&[x[0], x[2], x[4]]);
            // The page's x are rounded too: the geometry of the rounded state, 1e-5 apart.
            close(point(&r["points"][f][payload]), want, "payload");
        }
    }
    // The figure: one panel per coordinate with its unit, a legend entry per law.
    let svg = std::fs::read_to_string(dir.join("compare_test1.svg")).unwrap();
    for label in [
        "x [m]",
        "theta1 [rad]",
        "theta2 [rad]",
        "hinf: ",
        "lqr-step: ",
        "setpoint",
    ] {
        assert!(svg.contains(label), "{label}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// A synthetic run of the overhead crane: `x` moves to 1 m with a time constant of 0.4 s, or,
/// `diverging`, leaves for 100 m from 1.5 s and stops at 2 s.
fn synthetic(diverging: bool) -> Trajectory<8, 2> {
    let info = find("overhead").unwrap().info();
    let n = if diverging { 201 } else { 3001 };
    let t: Vec<f64> = (0..n).map(|k| k as f64 * 0.01).collect();
    let x: Vec<[f64; 8]> = t
        .iter()
        .map(|&t| {
            let mut x = [0.0; 8];
            x[0] = if diverging && t > 1.5 {
                100.0 * (t - 1.5)
            } else {
                1.0 - (-t / 0.4).exp()
            };
            x[4] = 0.05 * (-t / 0.5).exp() * (6.0 * t).sin();
            x
        })
        .collect();
    let mut x_d = vec![[0.0; 8]; n];
    for r in &mut x_d {
        r[0] = 1.0;
    }
    Trajectory {
        model: "overhead".into(),
        test: "test1".into(),
        state_names: info.states.iter().map(|s| s.to_string()).collect(),
        input_names: info.inputs.iter().map(|u| u.name.to_string()).collect(),
        x_hat: x.clone(),
        x,
        x_d,
        u: vec![[0.0; 2]; n],
        t,
        divergence: diverging.then_some(Divergence {
            t: 2.0,
            reason: DivergenceReason::LeftRange {
                coordinate: 0,
                value: 50.0,
            },
        }),
        ..Trajectory::default()
    }
}

/// The numbers written as text in an SVG (the tick labels).
fn numbers_in(svg: &str) -> Vec<f64> {
    svg.split("<text")
        .skip(1)
        .filter_map(|e| {
            let body = e.split('>').nth(1)?.split('<').next()?;
            body.trim().parse::<f64>().ok()
        })
        .collect()
}

#[test]
fn a_diverged_law_is_clipped_and_marked_and_the_axes_fit_the_others() {
    let info = find("overhead").unwrap().info();
    let (good, bad) = (synthetic(false), synthetic(true));
    let svg = compare_svg(
        info,
        "synthetic",
        &[("good", &good), ("bad", &bad)],
        &FigureParams::for_model(info),
    )
    .unwrap();
    assert!(svg.contains("bad: diverged at t = 2.00 s"), "legend");
    assert!(
        svg.contains("bad diverged at t = 2.00 s"),
        "mark in the panel"
    );
    assert!(svg.contains("good: settled in"));
    // Ticks: the time axis ends at 1.5 x the good run's motion (its swing is in band after
    // about 1.6 s), at least 3 s, far before its 30 s; no y tick reaches the diverged law's
    // 50 m.
    let ticks = numbers_in(&svg);
    assert!(!ticks.is_empty());
    let top = ticks.iter().copied().fold(f64::MIN, f64::max);
    assert!(top <= 5.0, "largest tick {top}");
    assert!(top >= 2.0, "the axis is at least 3 s long: {top}");
    // Every drawn point stays in the plot: clipped, not drawn over the figure's edges.
    let height: f64 = svg
        .split("height=\"")
        .nth(1)
        .and_then(|s| s.split('"').next())
        .and_then(|s| s.parse().ok())
        .unwrap();
    for poly in svg.split("points=\"").skip(1) {
        let pts = poly.split('"').next().unwrap();
        for p in pts.split_whitespace() {
            let y: f64 = p.split(',').nth(1).unwrap().parse().unwrap();
            assert!((0.0..=height).contains(&y), "{y} outside 0..{height}");
        }
    }
    // Both laws are drawn, in different colours; the second one dashed (many pieces).
    let polylines = |colour: &str| {
        svg.split("<polyline")
            .filter(|e| e.contains(colour))
            .count()
    };
    assert!(polylines("#0072B2") >= 4, "the first law, solid");
    assert!(polylines("#D55E00") > 8, "the second law, dashed");
    // Identical inputs, identical bytes.
    let again = compare_svg(
        info,
        "synthetic",
        &[("good", &good), ("bad", &bad)],
        &FigureParams::for_model(info),
    )
    .unwrap();
    assert_eq!(svg, again);
}
