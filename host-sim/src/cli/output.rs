//! How subcommands report: a readable table or one JSON object, and
//! one-line errors. The CLI's edge: library errors become lines here.

use serde::Serialize;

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

/// The library's errors, as their one line.
macro_rules! from_display {
    ($($t:ty),* $(,)?) => {$(
        impl From<$t> for CliError {
            fn from(e: $t) -> Self {
                CliError(e.to_string())
            }
        }
    )*};
}

from_display!(
    crate::ur::rtde_client::RtdeClientError,
    crate::input::InputError,
    crate::scene_file::SceneError,
    crate::problem::PlanError,
    crate::problem::GoalError,
    crate::trajectory::TrajectoryError,
    crate::trajectory::RateError,
    crate::link::LinkError,
    crate::pipeline::MotionError,
    crate::ur::UrError,
    crate::ur::script::ScriptError,
    crate::suite::SuiteError,
    crate::plot::PlotError,
);

/// The result of a subcommand.
pub type CliResult = Result<(), CliError>;

/// Prints `v` as one line of JSON on stdout.
pub fn print_json<T: Serialize + ?Sized>(v: &T) {
    match serde_json::to_string(v) {
        Ok(s) => println!("{s}"),
        Err(e) => eprintln!("urplan: JSON: {e}"),
    }
}

/// An `f32` as a JSON number with its shortest round-trip decimal form
/// (so `0.1519f32` prints as `0.1519`, not `0.15189999341964722`).
pub fn num(x: f32) -> serde_json::Value {
    serde_json::to_value(x).unwrap_or(serde_json::Value::Null)
}

/// A slice of `f32` as a JSON array of [`num`]s.
pub fn nums(xs: &[f32]) -> serde_json::Value {
    serde_json::Value::Array(xs.iter().map(|&x| num(x)).collect())
}

/// `xs` for a person: each with `digits` decimals, in brackets
/// (`[0.0123, -1.5708]`).
pub fn fixed<T: Into<f64> + Copy>(xs: &[T], digits: usize) -> String {
    let v: Vec<String> = xs
        .iter()
        .map(|&x| format!("{:.digits$}", x.into()))
        .collect();
    format!("[{}]", v.join(", "))
}

/// An optional number for a person: `digits` decimals, `-` when there is none.
pub fn opt<T: Into<f64> + Copy>(x: Option<T>, digits: usize) -> String {
    x.map_or("-".into(), |x| format!("{:.digits$}", x.into()))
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
