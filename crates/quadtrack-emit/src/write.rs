//! Writing the generated files: atomically, only when changed, and removing stale `.rs` files
//! that this emitter wrote before (and only those).

use std::collections::BTreeSet;
use std::fs;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use crate::emit::{is_generated, GeneratedFile};
use crate::error::{Error, Result};

/// What [`write_files`] did (or, for [`check_files`], would do). Paths are relative to the output
/// folder, `/`-separated, sorted.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct WriteReport {
    /// Files written (new or changed).
    pub written: Vec<String>,
    /// Files already up to date, left untouched.
    pub unchanged: Vec<String>,
    /// Stale generated `.rs` files removed from `src/`.
    pub removed: Vec<String>,
}

impl WriteReport {
    /// Whether the output folder was (or is) already up to date.
    pub fn is_clean(&self) -> bool {
        self.written.is_empty() && self.removed.is_empty()
    }
}

fn full_path(out: &Path, rel: &str) -> PathBuf {
    rel.split('/').fold(out.to_path_buf(), |p, c| p.join(c))
}

fn read_if_exists(path: &Path) -> Result<Option<Vec<u8>>> {
    match fs::read(path) {
        Ok(bytes) => Ok(Some(bytes)),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(Error::io(path, e)),
    }
}

/// Writes `contents` to `path` through a temporary file in the same folder and a rename, so a
/// reader never sees a half-written file. Creates the folder if needed.
///
/// # Errors
///
/// [`Error::Io`] naming the path that failed.
pub fn write_atomic(path: &Path, contents: &[u8]) -> Result<()> {
    let dir = path
        .parent()
        .ok_or_else(|| Error::Internal(format!("{} has no parent folder", path.display())))?;
    fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = dir.join(format!(".{name}.quadtrack-emit-{}.tmp", std::process::id()));
    let result = (|| {
        let mut file = fs::File::create(&tmp)?;
        file.write_all(contents)?;
        file.sync_all()?;
        drop(file);
        fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = fs::remove_file(&tmp);
        return Err(Error::io(path, e));
    }
    Ok(())
}

/// Generated `.rs` files under `out/src` that are not in `keep`: files whose first line carries
/// the emitter's header. Symbolic links are not followed; other files are never listed.
fn stale_files(out: &Path, keep: &BTreeSet<&str>) -> Result<Vec<String>> {
    let mut stale = Vec::new();
    let mut stack = vec![(out.join("src"), "src".to_owned())];
    while let Some((dir, rel)) = stack.pop() {
        let entries = match fs::read_dir(&dir) {
            Ok(e) => e,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => continue,
            Err(e) => return Err(Error::io(&dir, e)),
        };
        for entry in entries {
            let entry = entry.map_err(|e| Error::io(&dir, e))?;
            let ty = entry.file_type().map_err(|e| Error::io(entry.path(), e))?;
            let Some(name) = entry.file_name().to_str().map(str::to_owned) else {
                continue;
            };
            let child = format!("{rel}/{name}");
            if ty.is_dir() {
                stack.push((entry.path(), child));
            } else if ty.is_file() && name.ends_with(".rs") && !keep.contains(child.as_str()) {
                let bytes = fs::read(entry.path()).map_err(|e| Error::io(entry.path(), e))?;
                if is_generated(&String::from_utf8_lossy(&bytes)) {
                    stale.push(child);
                }
            }
        }
    }
    stale.sort();
    Ok(stale)
}

fn plan(out: &Path, files: &[GeneratedFile]) -> Result<WriteReport> {
    let mut report = WriteReport::default();
    let mut keep = BTreeSet::new();
    for f in files {
        if !keep.insert(f.path.as_str()) {
            return Err(Error::Internal(format!("{} emitted twice", f.path)));
        }
        let current = read_if_exists(&full_path(out, &f.path))?;
        if current.as_deref() == Some(f.contents.as_bytes()) {
            report.unchanged.push(f.path.clone());
        } else {
            report.written.push(f.path.clone());
        }
    }
    report.removed = stale_files(out, &keep)?;
    report.written.sort();
    report.unchanged.sort();
    Ok(report)
}

/// Reports what [`write_files`] would change, without touching anything (for freshness checks).
///
/// # Errors
///
/// [`Error::Io`] when a file cannot be read.
pub fn check_files(out: &Path, files: &[GeneratedFile]) -> Result<WriteReport> {
    plan(out, files)
}

/// Writes the generated files under `out`: each changed or new file atomically, unchanged files
/// not at all; then removes `.rs` files under `out/src` that carry the emitter's header but are no
/// longer generated, and the folders that this leaves empty. Nothing else under `out` is touched
/// (`export/`, `golden/`, `casadi_c/`, hand-written files).
///
/// # Errors
///
/// [`Error::Io`] naming the path that failed.
pub fn write_files(out: &Path, files: &[GeneratedFile]) -> Result<WriteReport> {
    let report = plan(out, files)?;
    let written: BTreeSet<&str> = report.written.iter().map(String::as_str).collect();
    for f in files.iter().filter(|f| written.contains(f.path.as_str())) {
        write_atomic(&full_path(out, &f.path), f.contents.as_bytes())?;
    }
    for rel in &report.removed {
        let path = full_path(out, rel);
        fs::remove_file(&path).map_err(|e| Error::io(&path, e))?;
        // Remove the folders this emptied, up to (not including) src/.
        let mut dir = path.parent().map(Path::to_path_buf);
        while let Some(d) = dir {
            if d == out.join("src") || fs::remove_dir(&d).is_err() {
                break;
            }
            dir = d.parent().map(Path::to_path_buf);
        }
    }
    Ok(report)
}
