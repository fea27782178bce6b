//! `crane eval`: every quantity of a model at one point, as JSON.
//!
//! With `--cases FILE` the cases array is read incrementally and every result is written as
//! soon as it is computed, so memory does not grow with the number of cases; the output is
//! one JSON array. If a case fails, the array is left unterminated (so it cannot be taken for
//! a complete result) and the exit code tells the class of the failure.

use super::{json_arg, model, usage, CliError};
use crane::report::stdout::{classify, emit};
use crane::study::UniqueMap;
use serde::de::{self, Deserializer, SeqAccess, Visitor};
use serde::Deserialize;
use serde_json::Value;
use std::fmt;
use std::io::{self, BufReader, BufWriter, Write};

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
        m.eval(&all, x, u).and_then(finite)
    };
    if let Some(path) = &args.cases {
        return stream_cases(path, eval);
    }
    let x: Vec<f64> = json_arg("x", args.x.as_deref().unwrap_or_default())?;
    let u: Vec<f64> = json_arg("u", args.u.as_deref().unwrap_or_default())?;
    let out = eval(&UniqueMap::new(), &x, &u)?;
    let text = serde_json::to_string_pretty(&out)
        .map_err(|e| CliError::Failed(format!("cannot format the result: {e}.")))?;
    emit(|w| writeln!(w, "{text}")).map(drop)
}

/// Why streaming stopped before the end of the array.
enum Stop {
    /// Case `k` could not be evaluated.
    Case(usize, CliError),
    /// Standard output failed (a closed pipe included).
    Output(io::Error),
}

/// The state of a streaming evaluation: the evaluator, the output and what stopped it.
struct Stream<'a, F> {
    eval: F,
    out: &'a mut dyn Write,
    written: usize,
    stop: Option<Stop>,
}

impl<F> Stream<'_, F> {
    /// Writes one result as an element of a pretty-printed array (two-space indent).
    fn write_item(&mut self, v: &Value) -> io::Result<()> {
        let text = serde_json::to_string_pretty(v).map_err(io::Error::other)?;
        self.out
            .write_all(if self.written == 0 { b"[\n" } else { b",\n" })?;
        for (i, line) in text.lines().enumerate() {
            if i > 0 {
                self.out.write_all(b"\n")?;
            }
            self.out.write_all(b"  ")?;
            self.out.write_all(line.as_bytes())?;
        }
        self.written += 1;
        Ok(())
    }
}

impl<'de, F> Visitor<'de> for &mut Stream<'_, F>
where
    F: Fn(&UniqueMap<f64>, &[f64], &[f64]) -> Result<Value, CliError>,
{
    type Value = ();

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a list of cases {\"params\"?: {...}, \"x\": [...], \"u\": [...]}")
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<(), A::Error> {
        let mut k = 0;
        while let Some(p) = seq.next_element::<Point>()? {
            let stop = match (self.eval)(&p.params, &p.x, &p.u) {
                Ok(v) => self.write_item(&v).err().map(Stop::Output),
                Err(e) => Some(Stop::Case(k, e)),
            };
            if let Some(stop) = stop {
                self.stop = Some(stop);
                return Err(de::Error::custom("stopped"));
            }
            k += 1;
        }
        Ok(())
    }
}

/// Evaluates every case of the file at `path`, streaming (see the module docs).
fn stream_cases<F>(path: &str, eval: F) -> Result<(), CliError>
where
    F: Fn(&UniqueMap<f64>, &[f64], &[f64]) -> Result<Value, CliError>,
{
    let file = std::fs::File::open(path)
        .map_err(|e| usage(format!("cannot read the cases file {path}: {e}.")))?;
    let stdout = io::stdout();
    let mut out = BufWriter::new(stdout.lock());
    let mut stream = Stream {
        eval,
        out: &mut out,
        written: 0,
        stop: None,
    };
    let mut de = serde_json::Deserializer::from_reader(BufReader::new(file));
    let parsed = (&mut de)
        .deserialize_seq(&mut stream)
        .and_then(|()| de.end());
    let (written, stop) = (stream.written, stream.stop.take());
    match stop {
        Some(Stop::Case(k, CliError::Input(m))) => {
            return Err(usage(format!("{path}: case {k}: {m}")))
        }
        Some(Stop::Case(k, CliError::Failed(m))) => {
            return Err(CliError::Failed(format!("{path}: case {k}: {m}")))
        }
        Some(Stop::Output(e)) => return classify(Err(e)).map(drop),
        None => {}
    }
    parsed.map_err(|e| usage(format!("{path}: invalid cases: {e}.")))?;
    let end: &[u8] = if written == 0 { b"[]\n" } else { b"\n]\n" };
    classify(out.write_all(end).and_then(|()| out.flush())).map(drop)
}
