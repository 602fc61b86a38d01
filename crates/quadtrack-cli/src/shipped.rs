//! The scenarios shipped in `scenarios/`, embedded at compile time, so that `--scenario NAME` finds
//! them by name from a binary built or installed anywhere (a path to a TOML file works as well).

use quadtrack_sim::Scenario;

/// Every file of `scenarios/`, by name (the file stem). `tests/shipped.rs` fails when a file of the
/// folder is missing here or differs from its embedded copy.
pub const SHIPPED: &[(&str, &str)] = &[
    (
        "crazyflie-tuned",
        include_str!("../../../scenarios/crazyflie-tuned.toml"),
    ),
    (
        "disturbance",
        include_str!("../../../scenarios/disturbance.toml"),
    ),
    ("drag", include_str!("../../../scenarios/drag.toml")),
    ("f32", include_str!("../../../scenarios/f32.toml")),
    (
        "figure-eight",
        include_str!("../../../scenarios/figure-eight.toml"),
    ),
    ("hover", include_str!("../../../scenarios/hover.toml")),
    (
        "hummingbird-tuned",
        include_str!("../../../scenarios/hummingbird-tuned.toml"),
    ),
    (
        "output-feedback",
        include_str!("../../../scenarios/output-feedback.toml"),
    ),
    ("paper", include_str!("../../../scenarios/paper.toml")),
    (
        "paper-literal",
        include_str!("../../../scenarios/paper-literal.toml"),
    ),
    (
        "paper-tuned",
        include_str!("../../../scenarios/paper-tuned.toml"),
    ),
    (
        "px4-quadx-tuned",
        include_str!("../../../scenarios/px4-quadx-tuned.toml"),
    ),
    ("realism", include_str!("../../../scenarios/realism.toml")),
    ("sines", include_str!("../../../scenarios/sines.toml")),
    ("zoh", include_str!("../../../scenarios/zoh.toml")),
];

/// The names of the shipped scenarios, comma separated (for messages).
pub fn names() -> String {
    SHIPPED
        .iter()
        .map(|(n, _)| *n)
        .collect::<Vec<_>>()
        .join(", ")
}

/// The embedded text of a shipped scenario.
pub fn get(name: &str) -> Option<&'static str> {
    SHIPPED.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
}

/// A scenario argument resolved to its text and the file name it is reported under: a shipped
/// name first (`drag` is `scenarios/drag.toml`, embedded), else a path to a TOML file. An argument
/// that is neither is an error that lists the shipped names.
pub fn text(arg: &str) -> Result<(String, String), String> {
    if let Some(t) = get(arg) {
        return Ok((t.to_string(), format!("scenarios/{arg}.toml")));
    }
    match std::fs::read_to_string(arg) {
        Ok(t) => Ok((t, arg.to_string())),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Err(format!(
            "scenario {arg:?}: no such file, and not a shipped scenario (shipped: {})",
            names()
        )),
        Err(e) => Err(format!("{arg}: {e}")),
    }
}

/// The scenario named or pointed to by `arg` ([`text`]), parsed and checked.
pub fn load(arg: &str) -> Result<Scenario, String> {
    let (t, file) = text(arg)?;
    let mut sc = Scenario::from_toml_str(&t, &file).map_err(|e| e.to_string())?;
    if sc.name.is_empty() {
        sc.name = std::path::Path::new(&file)
            .file_stem()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
    }
    Ok(sc)
}
