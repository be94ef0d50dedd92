//! How subcommands report: a readable table or one JSON object, and one-line errors.

use serde_json::Value;

/// What a subcommand failed on: one line naming the problem.
#[derive(Debug)]
pub struct CliError(pub String);

impl std::fmt::Display for CliError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for CliError {}

/// Builds a [`CliError`] from anything printable.
pub fn err(msg: impl Into<String>) -> CliError {
    CliError(msg.into())
}

/// The result of a subcommand.
pub type CliResult = Result<(), CliError>;

/// Prints `v` as one line of JSON on stdout.
pub fn print_json(v: &Value) {
    println!("{v}");
}

/// An `f32` as a JSON number with its shortest round-trip decimal form
/// (so `0.1519f32` prints as `0.1519`, not `0.15189999341964722`).
pub fn num(x: f32) -> Value {
    if !x.is_finite() {
        return Value::Null;
    }
    let s = format!("{x:?}");
    serde_json::from_str(&s).unwrap_or(Value::Null)
}

/// The value at `path` (object keys, outermost first) in a report object.
pub fn at<'a>(out: &'a serde_json::Map<String, Value>, path: &[&str]) -> Option<&'a Value> {
    let (first, rest) = path.split_first()?;
    rest.iter().try_fold(out.get(*first)?, |v, p| v.get(*p))
}

/// The value at `path` as report text: a string as it is, anything else as
/// JSON, `-` where the report has none.
pub fn text_at(out: &serde_json::Map<String, Value>, path: &[&str]) -> String {
    match at(out, path) {
        Some(Value::String(s)) => s.clone(),
        Some(other) => other.to_string(),
        None => "-".into(),
    }
}

/// A slice of `f32` as a JSON array of [`num`]s.
pub fn nums(xs: &[f32]) -> Value {
    Value::Array(xs.iter().map(|&x| num(x)).collect())
}

/// A number as a person would write it back: plain for 0 and magnitudes in
/// 1e-4 .. 1e6 (`0.25`, `1000`), scientific otherwise (`1e9`, `1e308`).
pub fn show(x: f64) -> String {
    let a = x.abs();
    if a == 0.0 || !a.is_finite() || (1e-4..1e6).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// A progress bar on stderr for `len` items of `what`, or `None` when the
/// output is JSON or stderr is not a terminal.
pub fn progress_bar(len: u64, what: &str, json: bool) -> Option<indicatif::ProgressBar> {
    use std::io::IsTerminal;
    if json || !std::io::stderr().is_terminal() {
        return None;
    }
    let b = indicatif::ProgressBar::new(len);
    b.set_style(
        indicatif::ProgressStyle::with_template(&format!(
            "{{bar:40}} {{pos}}/{{len}} {what}, {{elapsed}} elapsed, ETA {{eta}}"
        ))
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    Some(b)
}
