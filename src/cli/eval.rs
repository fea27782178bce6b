//! `crane eval`: every quantity of a model at one point, as JSON.
//!
//! With `--cases FILE` the cases array is read incrementally and every result is written as
//! soon as it is computed, so memory does not grow with the number of cases; the output is
//! one JSON array. If a case fails, the array is left unterminated (so it cannot be taken for
//! a complete result) and the exit code tells the class of the failure.

use super::{json_arg, model, usage, CliError};
use crane::eval::Evaluation;
use crane::report::stdout::{classify, emit};
use crane::study::UniqueMap;
use serde::Deserialize;
use serde_json::{json, Map, Value};
use std::io::{self, BufRead, BufReader, BufWriter, Write};

/// Arguments of `crane eval`.
#[derive(clap::Args)]
pub struct Args {
    /// Model name (see `crane models`).
    #[arg(long, default_value = "tower")]
    model: String,
    /// Parameter overrides as a JSON object, e.g. '{"m": 1.5}'.
    #[arg(long)]
    params: Option<String>,
    /// The state as a JSON list.
    #[arg(long, required_unless_present = "cases", conflicts_with = "cases")]
    x: Option<String>,
    /// The input as a JSON list.
    #[arg(long, required_unless_present = "cases", conflicts_with = "cases")]
    u: Option<String>,
    /// A JSON file with a list of {"params"?: {...}, "x": [...], "u": [...]}.
    #[arg(long)]
    cases: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Point {
    #[serde(default)]
    params: UniqueMap<f64>,
    x: Vec<f64>,
    u: Vec<f64>,
}

/// Where in a JSON value a `null` sits, if anywhere (`crane eval` never outputs one, so a
/// `null` can only be a non-finite number that the JSON builder replaced).
fn find_null(v: &Value, path: &mut String) -> bool {
    match v {
        Value::Null => true,
        Value::Array(items) => items.iter().enumerate().any(|(i, item)| {
            let len = path.len();
            path.push_str(&format!("[{i}]"));
            let found = find_null(item, path);
            if !found {
                path.truncate(len);
            }
            found
        }),
        Value::Object(map) => map.iter().any(|(k, item)| {
            let len = path.len();
            if !path.is_empty() {
                path.push('.');
            }
            path.push_str(k);
            let found = find_null(item, path);
            if !found {
                path.truncate(len);
            }
            found
        }),
        _ => false,
    }
}

/// Refuses a result holding a non-finite number.
fn finite(v: Value) -> Result<Value, CliError> {
    let mut path = String::new();
    if find_null(&v, &mut path) {
        Err(CliError::Failed(format!(
            "the evaluation gave a non-finite number in `{path}`, which JSON cannot represent."
        )))
    } else {
        Ok(v)
    }
}

/// The JSON object `crane eval` prints for one point (`points` by name).
fn to_json(e: &Evaluation) -> Value {
    let params: Map<String, Value> = e
        .params
        .iter()
        .map(|(name, v)| (name.clone(), json!(v)))
        .collect();
    let points: Map<String, Value> = e
        .points
        .iter()
        .map(|(name, r)| (name.clone(), json!(r)))
        .collect();
    json!({
        "model": e.model,
        "params": params,
        "x": Value::from(e.x.clone()),
        "u": Value::from(e.u.clone()),
        "M": Value::from(e.mass.clone()),
        "Cqd": Value::from(e.cqd.clone()),
        "G": Value::from(e.gravity.clone()),
        "f": Value::from(e.f.clone()),
        "g": Value::from(e.g.clone()),
        "xdot": Value::from(e.xdot.clone()),
        "A": Value::from(e.a.clone()),
        "B": Value::from(e.b.clone()),
        "points": points,
    })
}

/// Runs `crane eval`.
pub fn run(args: &Args) -> Result<(), CliError> {
    let m = model(&args.model)?;
    let base: UniqueMap<f64> = match &args.params {
        Some(text) => crane::registry::params_from_json("params", text)?,
        None => UniqueMap::new(),
    };
    let eval = |params: &UniqueMap<f64>, x: &[f64], u: &[f64]| {
        let mut all = base.clone();
        for (k, v) in params.iter() {
            all.insert(k.clone(), *v);
        }
        m.eval(&all, x, u).map(|e| to_json(&e)).and_then(finite)
    };
    if let Some(path) = &args.cases {
        return stream_cases(path, eval);
    }
    let x: Vec<f64> = json_arg("x", args.x.as_deref().unwrap_or_default())?;
    let u: Vec<f64> = json_arg("u", args.u.as_deref().unwrap_or_default())?;
    let out = eval(&UniqueMap::new(), &x, &u)?;
    let text = serde_json::to_string_pretty(&out).map_err(|e| {
        CliError::Failed(format!(
            "cannot format the result: {}.",
            crane::error::clause(e)
        ))
    })?;
    emit(|w| writeln!(w, "{text}")).map(drop)
}

/// Why streaming stopped before the end of the array.
enum Stop {
    /// The file is not a JSON array of cases (the message says where).
    Invalid(String),
    /// Case `k` could not be evaluated.
    Case(usize, CliError),
    /// Standard output failed (a closed pipe included).
    Output(io::Error),
}

/// Reads the JSON array from `r` one element at a time and hands each element's text to
/// `each` (memory: the largest element). Each element is then parsed on its own, with the
/// same number parser as `--x` and `--u`, so a case gives bit-identical results either way.
fn for_each_element(
    r: impl BufRead,
    mut each: impl FnMut(usize, &[u8]) -> Result<(), Stop>,
) -> Result<(), Stop> {
    let invalid = |m: &str| Stop::Invalid(m.to_string());
    let mut bytes = r.bytes();
    let mut next = move || -> Result<Option<u8>, Stop> {
        bytes
            .next()
            .transpose()
            .map_err(|e| Stop::Invalid(format!("cannot read: {e}")))
    };
    let skip_ws = |next: &mut dyn FnMut() -> Result<Option<u8>, Stop>| loop {
        match next()? {
            Some(b) if b.is_ascii_whitespace() => {}
            other => return Ok::<_, Stop>(other),
        }
    };
    if skip_ws(&mut next)? != Some(b'[') {
        return Err(invalid("expected a JSON array of cases"));
    }
    let mut buf = Vec::new();
    let mut k = 0;
    loop {
        buf.clear();
        let first = skip_ws(&mut next)?;
        if k == 0 && first == Some(b']') {
            break;
        }
        let (mut depth, mut in_str, mut esc) = (0usize, false, false);
        let mut byte = first;
        let end = loop {
            let Some(b) = byte else {
                return Err(invalid("the array is not closed"));
            };
            if in_str {
                if esc {
                    esc = false;
                } else if b == b'\\' {
                    esc = true;
                } else if b == b'"' {
                    in_str = false;
                }
            } else {
                match b {
                    b'"' => in_str = true,
                    b'[' | b'{' => depth += 1,
                    b']' | b'}' if depth == 0 => break b,
                    b']' | b'}' => depth -= 1,
                    b',' if depth == 0 => break b,
                    _ => {}
                }
            }
            buf.push(b);
            byte = next()?;
        };
        if end == b'}' {
            return Err(invalid("unbalanced `}` in the array"));
        }
        each(k, &buf)?;
        k += 1;
        if end == b']' {
            break;
        }
    }
    match skip_ws(&mut next)? {
        None => Ok(()),
        Some(_) => Err(invalid("trailing characters after the array")),
    }
}

/// Evaluates every case of the file at `path`, streaming (see the module docs).
fn stream_cases<F>(path: &str, eval: F) -> Result<(), CliError>
where
    F: Fn(&UniqueMap<f64>, &[f64], &[f64]) -> Result<Value, CliError>,
{
    let file = std::fs::File::open(path).map_err(|e| {
        usage(format!(
            "cannot read the cases file {path}: {}.",
            crane::error::clause(e)
        ))
    })?;
    let stdout = io::stdout();
    let mut out = BufWriter::new(stdout.lock());
    let mut written = 0usize;
    let result = for_each_element(BufReader::new(file), |k, text| {
        let p: Point =
            serde_json::from_slice(text).map_err(|e| Stop::Invalid(format!("case {k}: {e}")))?;
        let v = eval(&p.params, &p.x, &p.u).map_err(|e| Stop::Case(k, e))?;
        write_item(&mut out, written, &v).map_err(Stop::Output)?;
        written += 1;
        Ok(())
    });
    match result {
        Err(Stop::Invalid(m)) => Err(usage(format!("{path}: invalid cases: {m}."))),
        Err(Stop::Case(k, CliError::Input(m))) => Err(usage(format!("{path}: case {k}: {m}"))),
        Err(Stop::Case(k, CliError::Failed(m))) => {
            Err(CliError::Failed(format!("{path}: case {k}: {m}")))
        }
        Err(Stop::Output(e)) => classify(Err(e)).map(drop),
        Ok(()) => {
            let end: &[u8] = if written == 0 { b"[]\n" } else { b"\n]\n" };
            classify(out.write_all(end).and_then(|()| out.flush())).map(drop)
        }
    }
}

/// Writes result number `index` as an element of a pretty-printed array (two-space indent,
/// the layout of `serde_json::to_string_pretty` of the whole array).
fn write_item(out: &mut impl Write, index: usize, v: &Value) -> io::Result<()> {
    let text = serde_json::to_string_pretty(v).map_err(io::Error::other)?;
    out.write_all(if index == 0 { b"[\n" } else { b",\n" })?;
    for (i, line) in text.lines().enumerate() {
        if i > 0 {
            out.write_all(b"\n")?;
        }
        out.write_all(b"  ")?;
        out.write_all(line.as_bytes())?;
    }
    Ok(())
}
