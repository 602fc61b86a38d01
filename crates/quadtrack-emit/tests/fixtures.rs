//! Golden fixtures, prost-build style: `tests/fixtures/<case>/export.json` is a small handwritten
//! export; a case with one function keeps the emitted function file in `expected.rs`, a case with
//! several keeps the whole emitted crate in `expected/` (each file as `<path>.expected`). Any difference fails with a line diff.
//! Bless intended changes with `UPDATE_FIXTURES=1 cargo test -p quadtrack-emit --test fixtures`.

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};

use quadtrack_emit::emit::{emit_function, Header};
use quadtrack_emit::{compile, generate, EmitOptions};

fn fixtures_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests")
        .join("fixtures")
}

fn cases() -> Vec<PathBuf> {
    let mut cases: Vec<PathBuf> = fs::read_dir(fixtures_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.join("export.json").is_file())
        .collect();
    cases.sort();
    assert!(
        cases.len() >= 4,
        "fixtures missing in {}",
        fixtures_dir().display()
    );
    cases
}

/// A readable line diff (longest common subsequence; fixtures are small).
fn diff(expected: &str, actual: &str) -> String {
    let a: Vec<&str> = expected.lines().collect();
    let b: Vec<&str> = actual.lines().collect();
    let mut lcs = vec![vec![0usize; b.len() + 1]; a.len() + 1];
    for i in (0..a.len()).rev() {
        for j in (0..b.len()).rev() {
            lcs[i][j] = if a[i] == b[j] {
                lcs[i + 1][j + 1] + 1
            } else {
                lcs[i + 1][j].max(lcs[i][j + 1])
            };
        }
    }
    let (mut i, mut j, mut out) = (0, 0, String::new());
    while i < a.len() || j < b.len() {
        if i < a.len() && j < b.len() && a[i] == b[j] {
            i += 1;
            j += 1;
        } else if i < a.len() && (j == b.len() || lcs[i + 1][j] >= lcs[i][j + 1]) {
            out += &format!("-{:>4} | {}\n", i + 1, a[i]);
            i += 1;
        } else {
            out += &format!("+{:>4} | {}\n", j + 1, b[j]);
            j += 1;
        }
    }
    if out.is_empty() && expected != actual {
        out = "(only line endings or the final newline differ)\n".into();
    }
    out
}

fn update() -> bool {
    std::env::var_os("UPDATE_FIXTURES").is_some_and(|v| v == "1")
}

/// Compares `actual` with the file at `path` (or writes it when blessing); returns a failure text.
fn compare(path: &Path, actual: &str) -> Option<String> {
    if update() {
        fs::create_dir_all(path.parent().unwrap()).unwrap();
        fs::write(path, actual).unwrap();
        return None;
    }
    match fs::read_to_string(path) {
        Ok(expected) if expected == actual => None,
        Ok(expected) => Some(format!(
            "{} differs from the emitter's output (- expected, + actual):\n{}",
            path.display(),
            diff(&expected, actual)
        )),
        Err(e) => Some(format!("{}: {e}", path.display())),
    }
}

fn expected_tree(dir: &Path) -> BTreeMap<String, PathBuf> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(entries) = fs::read_dir(&d) else {
            continue;
        };
        for e in entries {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let rel = p
                    .strip_prefix(dir)
                    .unwrap()
                    .to_string_lossy()
                    .replace('\\', "/");
                out.insert(rel, p);
            }
        }
    }
    out
}

#[test]
fn fixtures_match() {
    let mut failures = Vec::new();
    for case in cases() {
        let text = fs::read_to_string(case.join("export.json")).unwrap();
        let law = compile(&text).unwrap_or_else(|e| panic!("{}: {e}", case.display()));
        if law.functions.len() == 1 {
            let actual = emit_function(&Header::of(&law), &law.functions[0]).unwrap();
            failures.extend(compare(&case.join("expected.rs"), &actual));
        } else {
            let files = generate(&text, &EmitOptions::default()).unwrap();
            let dir = case.join("expected");
            let mut stale = expected_tree(&dir);
            for f in &files {
                // Stored as `<path>.expected`, so that no `Cargo.toml` or `lib.rs` in the fixtures
                // is mistaken for a package or a crate by cargo, rust-analyzer or scripts.
                let rel = format!("{}.expected", f.path);
                stale.remove(&rel);
                failures.extend(compare(&dir.join(&rel), &f.contents));
            }
            for (rel, path) in stale {
                if update() {
                    fs::remove_file(path).unwrap();
                } else {
                    failures.push(format!(
                        "{}: expected file {rel} is no longer emitted",
                        case.display()
                    ));
                }
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{}\n\nIf the change is intended, rerun with UPDATE_FIXTURES=1 to bless:\n    \
         UPDATE_FIXTURES=1 cargo test -p quadtrack-emit --test fixtures",
        failures.join("\n")
    );
}

#[test]
fn emission_is_deterministic() {
    for case in cases() {
        let text = fs::read_to_string(case.join("export.json")).unwrap();
        let first = generate(&text, &EmitOptions::default()).unwrap();
        let second = generate(&text, &EmitOptions::default()).unwrap();
        assert_eq!(first, second, "{}", case.display());
    }
}

#[test]
fn every_emitted_rust_file_parses() {
    for case in cases() {
        let text = fs::read_to_string(case.join("export.json")).unwrap();
        for f in generate(&text, &EmitOptions::default()).unwrap() {
            if f.path.ends_with(".rs") {
                syn::parse_file(&f.contents)
                    .unwrap_or_else(|e| panic!("{} {}: {e}", case.display(), f.path));
            }
        }
    }
}

#[test]
fn diff_is_readable() {
    let d = diff("a\nb\nc\n", "a\nB\nc\nd\n");
    assert_eq!(d, "-   2 | b\n+   2 | B\n+   4 | d\n");
}
