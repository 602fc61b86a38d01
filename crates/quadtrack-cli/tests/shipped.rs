//! `--scenario NAME` finds every shipped scenario by name from the embedded copies, a path still
//! works, and an unknown name is an error that lists the shipped names.

use quadtrack_cli::shipped;
use std::path::{Path, PathBuf};
use std::process::Command;

fn scenarios_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios")
}

#[test]
fn every_file_of_scenarios_is_embedded_verbatim() {
    let mut on_disk: Vec<String> = std::fs::read_dir(scenarios_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
        .collect();
    on_disk.sort();
    let mut embedded: Vec<String> = shipped::SHIPPED
        .iter()
        .map(|(n, _)| n.to_string())
        .collect();
    embedded.sort();
    assert_eq!(
        on_disk, embedded,
        "add the new file of scenarios/ to shipped::SHIPPED"
    );
    for (name, text) in shipped::SHIPPED {
        let file = std::fs::read_to_string(scenarios_dir().join(format!("{name}.toml"))).unwrap();
        assert_eq!(&file, text, "{name}");
        let sc = shipped::load(name).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(sc.file, format!("scenarios/{name}.toml"));
    }
}

#[test]
fn an_unknown_name_lists_the_shipped_ones() {
    let e = shipped::load("no-such-scenario").unwrap_err();
    assert!(
        e.contains("no such file, and not a shipped scenario"),
        "{e}"
    );
    for name in ["paper", "drag", "realism"] {
        assert!(e.contains(name), "{e}");
    }
}

#[test]
fn simulate_finds_drag_by_name_from_another_folder() {
    // Run from a folder without scenarios/, as a binary installed elsewhere would be.
    let cwd = std::env::temp_dir().join(format!("quadtrack-shipped-{}", std::process::id()));
    std::fs::create_dir_all(&cwd).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_quadtrack"))
        .current_dir(&cwd)
        .args(["check-gains", "--scenario", "drag"])
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(
        out.contains("check-gains: drag (scenarios/drag.toml)"),
        "{out}"
    );
    // The drag scenario's own D is read: the report says (40)-(41) hold for D = 0 only.
    assert!(
        out.contains("linear drag D = diag(0.150, 0.150, 0.250)"),
        "{out}"
    );
    // A path works too, and reports the path.
    let path = scenarios_dir().join("hover.toml");
    let o = Command::new(env!("CARGO_BIN_EXE_quadtrack"))
        .current_dir(&cwd)
        .args(["check-gains", "--scenario", path.to_str().unwrap()])
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(out.contains("hover.toml)"), "{out}");
    let o = Command::new(env!("CARGO_BIN_EXE_quadtrack"))
        .current_dir(&cwd)
        .args(["simulate", "--scenario", "nope", "--out", "x"])
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(
        err.contains("(shipped: crazyflie-tuned, disturbance, drag,"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&cwd);
}
