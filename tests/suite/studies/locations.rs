//! Every field of every shipped study file, given a value the study must refuse, is reported
//! at exactly that value (or, for a map key, at the key): `path:line:col`, 1-based, columns in
//! characters. The fields are enumerated from the file's RON tree, so a field added to a
//! shipped study is covered, and one without a bad value below fails the test.

use crane::registry::{models, AnyModel, RunOptions, StudySource};
use crane_ron::{scan, Node, Pos};

/// One place in a study file to spoil: its kind (the path with item numbers left out, e.g.
/// `.tests[].duration`, `.controller.q{key}`), the text it spans and where the error belongs.
struct Target {
    kind: String,
    /// Byte range of the text replaced.
    span: (usize, usize),
    /// Where the error must be reported.
    at: Pos,
}

/// A value the resolver (or ron) must refuse in a place of `kind`; `None`: none defined.
fn bad_value(kind: &str) -> Option<&'static str> {
    if kind.ends_with("{key}") {
        // Every map of a study is keyed by a state, input, output or coordinate name.
        return Some("\"no_such_name\"");
    }
    Some(match kind {
        ".doc" | ".tests[].description" => "1.0",
        ".ts" => "0.0",
        ".plant_substeps" => "0",
        ".noise{}" => "-1.0",
        ".initial_estimate" => "Nonsense",
        ".controller.law" => "\"no_such_law\"",
        ".controller.q{}" => "-1.0",
        ".controller.r" => "0.0",
        ".controller.rho" => "-1.0",
        ".controller.rho_factor" => "0.5",
        ".controller.limits{}" => "(1.0, -1.0)",
        ".controller.feedforward" | ".controller.disturbance_feedforward" => "3",
        ".controller.error_limits{}" => "0.0",
        ".controller.integral_time" => "-1.0",
        ".controller.linearize_at" | ".controller.disturbance_channel" => "\"nowhere\"",
        ".controller.disturbance_point" | ".tests[].wind.point" => "\"no_such_point\"",
        ".tests[].sensor_fault.output" => "\"no_such_output\"",
        ".tests[].sensor_fault.kind" => "\"broken\"",
        ".tests[].sensor_fault.start" => "-1.0",
        ".tests[].load{}"
        | ".tests[].sensor_fault.size"
        | ".tests[].wind.steady[]"
        | ".tests[].wind.gusts[].start"
        | ".tests[].wind.gusts[].peak[]" => "NaN",
        ".tests[].wind.gusts[].duration" | ".tests[].wind.turbulence.intensity[]" => "-1.0",
        ".tests[].wind.turbulence.time_constant" => "0.0",
        ".tests[].wind.turbulence.seed" => "-1",
        ".tests[].delay" => "100001",
        ".tests[].plant{}" => "-1.0",
        ".filter.q_f{}" | ".filter.disturbance{}" | ".filter.disturbance_initial{}" => "-1.0",
        ".filter.p0{}" | ".filter.r{}" => "0.0",
        ".filter.theta" => "-10.0",
        ".filter.existence_margin" | ".filter.theta_backoff" => "1.0",
        ".filter.max_backoffs" => "1001",
        ".filter.substeps" | ".filter.innovation_periods" => "0",
        ".filter.innovation_threshold" => "-1.0",
        ".sweep.parameter" => "\"no_such_parameter\"",
        ".sweep.test" => "99",
        ".sweep.deltas[]" => "-100.0",
        ".tests[].name" => "\"bad name\"",
        ".tests[].duration" => "0.0",
        ".tests[].x0{}"
        | ".tests[].reference.Constant(0){}"
        | ".tests[].reference.Steps(0)[](0)"
        | ".tests[].reference.Steps(0)[](1){}"
        | ".tests[].reference.Sinusoids.base{}"
        | ".tests[].reference.Sinusoids.waves[].amplitude"
        | ".tests[].reference.Sinusoids.waves[].phase"
        | ".tests[].disturbances[].start"
        | ".tests[].disturbances[].force{}" => "NaN",
        ".tests[].reference.Sinusoids.waves[].coordinate" => "\"no_such_coordinate\"",
        ".tests[].reference.Sinusoids.waves[].period" => "0.0",
        ".tests[].disturbances[].duration" => "-1.0",
        _ => return None,
    })
}

/// Byte offset of `p` in `text`.
fn offset(text: &str, p: Pos) -> usize {
    let line_start: usize = text
        .split_inclusive('\n')
        .take(p.line - 1)
        .map(str::len)
        .sum();
    let line = &text[line_start..];
    line_start
        + line
            .char_indices()
            .nth(p.col - 1)
            .map_or(line.len(), |(i, _)| i)
}

/// Byte range of the value `n` (a leaf, or a bracketed value without strings inside).
fn span(text: &str, n: &Node) -> (usize, usize) {
    let start = offset(text, n.at());
    match n {
        Node::Str { end, .. } => (start, offset(text, *end) + 1),
        Node::Atom { text: t, .. } => (start, start + t.len()),
        _ => {
            let mut depth = 0usize;
            for (i, c) in text[start..].char_indices() {
                match c {
                    '(' | '[' | '{' => depth += 1,
                    ')' | ']' | '}' => {
                        depth -= 1;
                        if depth == 0 {
                            return (start, start + i + 1);
                        }
                    }
                    _ => {}
                }
            }
            panic!("unbalanced value at {:?}", n.at())
        }
    }
}

/// Every leaf, map key and map value under `n`, whose kind starts with `kind`.
fn targets(text: &str, n: &Node, kind: &str, out: &mut Vec<Target>) {
    let leaf = |out: &mut Vec<Target>, kind: String, n: &Node| {
        out.push(Target {
            kind,
            span: span(text, n),
            at: n.at(),
        })
    };
    match n {
        Node::Str { .. } | Node::Atom { .. } => leaf(out, kind.to_string(), n),
        Node::Fields { name, fields, .. } => {
            let kind = match name {
                Some(v) if !kind.is_empty() => format!("{kind}.{v}"),
                _ => kind.to_string(),
            };
            for (f, _, v) in fields {
                targets(text, v, &format!("{kind}.{f}"), out);
            }
        }
        Node::Seq { at, name, items } => {
            let list = text[offset(text, *at)..].starts_with('[');
            let kind = match name {
                Some(v) => format!("{kind}.{v}"),
                None => kind.to_string(),
            };
            for (i, v) in items.iter().enumerate() {
                let item = if list {
                    format!("{kind}[]")
                } else {
                    format!("{kind}({i})")
                };
                targets(text, v, &item, out);
            }
        }
        Node::Map { entries, .. } => {
            for (k, v) in entries {
                leaf(out, format!("{kind}{{key}}"), k);
                // A map's value is spoilt whole (a pair of limits, too).
                leaf(out, format!("{kind}{{}}"), v);
            }
        }
    }
}

/// The shipped study files, each with the model it belongs to.
fn shipped_studies() -> Vec<(String, String, &'static dyn AnyModel)> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("model");
    let mut files: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|f| f.ends_with(".study.ron"))
        .collect();
    files.sort();
    assert!(!files.is_empty(), "no study files in {}", dir.display());
    files
        .into_iter()
        .map(|f| {
            let path = format!("model/{f}");
            // A model's own study, or a further study beside it (`NAME.hard.study.ron` for the
            // model of `NAME.ron`).
            let stem = f.split('.').next().unwrap_or_default();
            let beside = format!("model/{stem}.ron");
            let model = *models()
                .iter()
                .find(|m| m.study_path().as_deref() == Some(path.as_str()))
                .or_else(|| models().iter().find(|m| m.file() == beside))
                .unwrap_or_else(|| panic!("no model has the study {path}"));
            let text = std::fs::read_to_string(dir.join(&f)).unwrap();
            (path, text, model)
        })
        .collect()
}

/// The error of resolving `text` as `model`'s study (every section, no run).
fn resolve_error(model: &dyn AnyModel, path: &str, text: &str) -> Option<String> {
    let options = RunOptions {
        study: Some(StudySource {
            path: path.into(),
            text: text.into(),
        }),
        ..RunOptions::default()
    };
    model.tests(&options).err().map(|e| e.to_string())
}

/// Spoils every place of `text` in turn; returns the number of places reported right, and
/// pushes a line per failure.
fn check_every_place(
    path: &str,
    text: &str,
    model: &dyn AnyModel,
    failures: &mut Vec<String>,
) -> usize {
    assert_eq!(resolve_error(model, path, text), None, "{path} as given");
    let root = scan(text).unwrap_or_else(|| panic!("{path}: the scanner gives up"));
    let mut all = Vec::new();
    targets(text, &root, "", &mut all);
    let mut checked = 0;
    for t in all {
        let Some(bad) = bad_value(&t.kind) else {
            failures.push(format!(
                "{path}:{}:{}: no bad value defined for `{}`",
                t.at.line, t.at.col, t.kind
            ));
            continue;
        };
        let spoilt = format!("{}{bad}{}", &text[..t.span.0], &text[t.span.1..]);
        let want = format!("{path}:{}:{}: ", t.at.line, t.at.col);
        match resolve_error(model, path, &spoilt) {
            Some(e) if e.starts_with(&want) => checked += 1,
            Some(e) => failures.push(format!("`{}` = {bad} at {want}reported {e}", t.kind)),
            None => failures.push(format!("`{}` = {bad} at {want}accepted", t.kind)),
        }
    }
    checked
}

/// `text` with the optional settings it leaves out written in (valid values), so that every
/// kind of field is spoilt on every model: inserted right after the opening of the
/// controller, the filter and the first test.
fn with_every_field(text: &str, model: &dyn AnyModel) -> String {
    let root = scan(text).unwrap();
    let info = model.info();
    let output = info.states[info.outputs[0]];
    let coordinate = info.coordinates[0].name;
    let input = info.inputs[0].name;
    let point = info.points[0];
    let sections = [
        (
            root.field("controller").unwrap(),
            vec![
                ("integral_time", "5.0".to_string()),
                ("disturbance_feedforward", "true".into()),
                ("disturbance_channel", "\"identity\"".into()),
                ("disturbance_point", format!("\"{point}\"")),
            ],
        ),
        (
            root.field("filter").unwrap(),
            vec![
                ("r", format!("{{\"{output}\": 1e-6}}")),
                ("existence_margin", "0.1".into()),
                ("theta_backoff", "0.5".into()),
                ("max_backoffs", "5".into()),
                ("substeps", "2".into()),
                ("innovation_threshold", "1000.0".into()),
                ("innovation_periods", "25".into()),
            ],
        ),
        (
            root.field("tests").unwrap().item(0).unwrap(),
            vec![
                (
                    "disturbances",
                    format!("[(start: 1.0, duration: 0.5, force: {{\"{coordinate}\": 1.0}})]"),
                ),
                ("load", format!("{{\"{input}\": 0.1}}")),
                (
                    "sensor_fault",
                    format!("(output: \"{output}\", kind: \"spike\", start: 1.0, size: 0.1)"),
                ),
                (
                    "wind",
                    format!(
                        "(point: \"{point}\", steady: [0.1, 0.0, 0.0], \
                         gusts: [(start: 1.0, duration: 1.0, peak: [0.5, 0.0, 0.0])], \
                         turbulence: (intensity: [0.1, 0.1, 0.0], time_constant: 1.0, seed: 3))"
                    ),
                ),
                ("delay", "2".into()),
            ],
        ),
    ];
    let mut inserts: Vec<(usize, String)> = sections
        .iter()
        .map(|(node, fields)| {
            let missing: String = fields
                .iter()
                .filter(|(f, _)| node.field(f).is_none())
                .map(|(f, v)| format!("{f}: {v}, "))
                .collect();
            (offset(text, node.at()) + 1, missing)
        })
        .collect();
    inserts.sort_by_key(|(at, _)| std::cmp::Reverse(*at));
    let mut out = text.to_string();
    for (at, s) in inserts {
        out.insert_str(at, &s);
    }
    out
}

#[test]
fn every_bad_value_of_every_shipped_study_is_reported_at_that_value() {
    let mut failures = Vec::new();
    let mut checked = 0;
    for (path, text, model) in shipped_studies() {
        checked += check_every_place(&path, &text, model, &mut failures);
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    assert!(checked > 100, "only {checked} places checked");
}

#[test]
fn every_kind_of_field_is_reported_at_its_value_on_every_model() {
    let mut failures = Vec::new();
    for (path, text, model) in shipped_studies() {
        let full = with_every_field(&text, model);
        assert_ne!(full, text, "{path}: nothing to add");
        check_every_place(&path, &full, model, &mut failures);
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn fields_left_out_are_reported_at_the_struct_that_lacks_them() {
    for (path, text, model) in shipped_studies() {
        let root = scan(&text).unwrap();
        let Some(Node::Fields { fields, at, .. }) = root.field("controller") else {
            panic!("{path}: no controller section");
        };
        // The controller without `r` (or without `q`): at the section's opening.
        for field in ["r", "q"] {
            let Some((_, name, v)) = fields.iter().find(|(f, _, _)| f == field) else {
                continue;
            };
            let (start, mut end) = (offset(&text, *name), span(&text, v).1);
            if text[end..].starts_with(',') {
                end += 1;
            }
            let spoilt = format!("{}{}", &text[..start], &text[end..]);
            let e = resolve_error(model, &path, &spoilt).expect("accepted");
            let want = format!("{path}:{}:{}: ", at.line, at.col);
            assert!(e.starts_with(&want), "without `{field}`: {e}, want {want}");
            assert!(e.contains(&format!("needs `{field}`")), "{e}");
        }
    }
}

#[test]
fn command_line_values_name_their_argument() {
    use crane::study::{ControllerSpec, FilterSpec};
    for (path, text, model) in shipped_studies() {
        let study = Some(StudySource {
            path: path.clone(),
            text: text.clone(),
        });
        let controller = ControllerSpec {
            r: Some(0.0),
            ..ControllerSpec::default()
        };
        let filter = FilterSpec {
            theta: Some(-10.0),
            ..FilterSpec::default()
        };
        let e = model
            .tests(&RunOptions {
                study: study.clone(),
                controller,
                ..RunOptions::default()
            })
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("--controller: `r` must be"), "{path}: {e}");
        let e = model
            .tests(&RunOptions {
                study,
                filter,
                ..RunOptions::default()
            })
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("--filter: `theta` must be"), "{path}: {e}");
    }
}
