//! The layering of `urplan-host-sim`: the library (everything outside
//! `src/cli/`) uses no clap and imports no command module, and no library
//! function returns `Result<_, String>` (errors are enums; strings are made
//! at the CLI and Python edges). Checked on the source text.

use std::path::{Path, PathBuf};

/// Library files that still break a rule, and why. Each is another
/// change's to fix; remove it from here when it is.
const KNOWN: &[(&str, &str)] = &[
    // The simulator's private reasons (why a text is not urplan's program,
    // why a URCL socket or a dashboard `load` failed) are strings that go to
    // its log and to the client as UR's wording; none crosses the library's
    // public API.
    ("ur/sim/script.rs", "private String reasons"),
    ("ur/sim/external_control.rs", "private String reasons"),
    ("ur/sim/dashboard.rs", "private String reasons"),
];

fn library_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            if p.file_name().is_some_and(|n| n != "cli") {
                library_files(&p, out);
            }
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The code of a line: without its `//` comment.
fn code(line: &str) -> &str {
    line.split("//").next().unwrap_or("")
}

#[test]
fn the_library_uses_no_clap_no_command_module_and_no_string_errors() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    library_files(&src, &mut files);
    assert!(files.len() > 20, "{files:?}");
    let mut bad = Vec::new();
    for f in &files {
        let rel = f
            .strip_prefix(&src)
            .unwrap()
            .to_string_lossy()
            .replace('\\', "/");
        if rel == "lib.rs" || rel == "main.rs" || KNOWN.iter().any(|(k, _)| *k == rel) {
            continue;
        }
        let text = std::fs::read_to_string(f).unwrap();
        for (n, line) in text.lines().enumerate() {
            let c = code(line);
            if c.contains("clap") || c.contains("crate::cli") || c.contains("super::cli") {
                bad.push(format!("{rel}:{}: {}", n + 1, line.trim()));
            }
            if c.contains("->") && c.contains("Result<") && c.contains(", String>") {
                bad.push(format!("{rel}:{}: {}", n + 1, line.trim()));
            }
        }
    }
    assert!(
        bad.is_empty(),
        "library lines breaking the layering:\n{}",
        bad.join("\n")
    );
    // Every known exception still exists (a stale entry would hide a fix).
    for (k, why) in KNOWN {
        assert!(
            src.join(k).exists(),
            "{k} ({why}) is gone: drop it from KNOWN"
        );
    }
}
