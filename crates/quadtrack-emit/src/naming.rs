//! How export names become Rust names.
//!
//! Export names are ASCII identifiers that may be mixed case (`Omega`, `det_G1`, `F_d_hat`).
//! Fields, parameters, functions and modules use [`snake_case`], output structs
//! [`camel_case`] + `Output`, constants [`upper_case`]. Two names that map to the same Rust name
//! are an error (reported by [`crate::validate`]), never silently renamed.

/// Rust's keywords (strict and reserved, all editions), which cannot be used as plain identifiers.
pub const KEYWORDS: &[&str] = &[
    "as", "break", "const", "continue", "crate", "else", "enum", "extern", "false", "fn", "for",
    "if", "impl", "in", "let", "loop", "match", "mod", "move", "mut", "pub", "ref", "return",
    "self", "Self", "static", "struct", "super", "trait", "true", "type", "unsafe", "use", "where",
    "while", "async", "await", "dyn", "abstract", "become", "box", "do", "final", "macro",
    "override", "priv", "typeof", "unsized", "virtual", "yield", "try", "gen", "union",
];

/// Whether `name` is an identifier of the export format: `[A-Za-z_][A-Za-z0-9_]*`.
pub fn is_export_ident(name: &str) -> bool {
    let mut chars = name.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// Whether `name` can be used as a plain Rust identifier (an identifier, not `_`, not a keyword).
pub fn is_rust_ident(name: &str) -> bool {
    is_export_ident(name) && name != "_" && !KEYWORDS.contains(&name)
}

/// `snake_case`: lower case, with an underscore where a lower-case letter or a digit is followed
/// by an upper-case letter, and runs of underscores inside the name collapsed to one (rustc's
/// `non_snake_case` lint rejects double underscores). Leading and trailing underscores are kept.
///
/// `Omega` -> `omega`, `det_G1` -> `det_g1`, `F_d_hat` -> `f_d_hat`, `dOmega` -> `d_omega`.
pub fn snake_case(name: &str) -> String {
    let lead = name.len() - name.trim_start_matches('_').len();
    let trail = name.len() - name.trim_end_matches('_').len();
    if lead == name.len() {
        return name.to_owned();
    }
    let core = &name[lead..name.len() - trail];
    let mut out = String::with_capacity(name.len() + 4);
    out.push_str(&name[..lead]);
    let mut prev: Option<char> = None;
    for c in core.chars() {
        if c == '_' {
            if prev != Some('_') {
                out.push('_');
            }
        } else {
            if c.is_ascii_uppercase()
                && prev.is_some_and(|p| p.is_ascii_lowercase() || p.is_ascii_digit())
            {
                out.push('_');
            }
            out.push(c.to_ascii_lowercase());
        }
        prev = Some(c);
    }
    out.push_str(&name[name.len() - trail..]);
    out
}

/// `CamelCase` of a name: the [`snake_case`] words, each with its first letter upper-cased.
///
/// `step` -> `Step`, `f` -> `F`, `det_G1` -> `DetG1`, `F_d_hat` -> `FDHat`.
pub fn camel_case(name: &str) -> String {
    snake_case(name)
        .split('_')
        .filter(|w| !w.is_empty())
        .map(|w| {
            let mut cs = w.chars();
            cs.next().map_or_else(String::new, |c| {
                c.to_ascii_uppercase().to_string() + cs.as_str()
            })
        })
        .collect()
}

/// `UPPER_CASE` constant name of an option key: [`snake_case`] upper-cased, any character that is
/// not `[A-Za-z0-9_]` replaced by `_`, and a leading `_` added before a digit.
///
/// `sigma` -> `SIGMA`, `mass-model` -> `MASS_MODEL`.
pub fn upper_case(name: &str) -> String {
    let cleaned: String = name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    let mut out = snake_case(&cleaned).to_ascii_uppercase();
    if out.starts_with(|c: char| c.is_ascii_digit()) || out.is_empty() {
        out.insert(0, '_');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn snake_case_examples() {
        let cases = [
            ("Omega", "omega"),
            ("det_G1", "det_g1"),
            ("F_d_hat", "f_d_hat"),
            ("x", "x"),
            ("eta1", "eta1"),
            ("dOmega", "d_omega"),
            ("R_dT", "r_d_t"),
            ("ABC", "abc"),
            ("q2R", "q2_r"),
            ("a__b", "a_b"),
            ("_x", "_x"),
            ("x_", "x_"),
            ("_", "_"),
        ];
        for (input, expected) in cases {
            assert_eq!(snake_case(input), expected, "{input}");
        }
    }

    #[test]
    fn camel_and_upper_case_examples() {
        assert_eq!(camel_case("step"), "Step");
        assert_eq!(camel_case("f"), "F");
        assert_eq!(camel_case("det_G1"), "DetG1");
        assert_eq!(camel_case("F_d_hat"), "FDHat");
        assert_eq!(camel_case("omega_d2"), "OmegaD2");
        assert_eq!(upper_case("sigma"), "SIGMA");
        assert_eq!(upper_case("mass-model"), "MASS_MODEL");
        assert_eq!(upper_case("2nd"), "_2ND");
        assert_eq!(upper_case("maxIter"), "MAX_ITER");
    }

    #[test]
    fn identifiers() {
        assert!(is_export_ident("F_d_hat"));
        assert!(is_export_ident("_"));
        assert!(!is_export_ident("1x"));
        assert!(!is_export_ident("a-b"));
        assert!(!is_export_ident(""));
        assert!(!is_export_ident("é"));
        assert!(is_rust_ident("x"));
        assert!(!is_rust_ident("_"));
        assert!(!is_rust_ident("type"));
        assert!(!is_rust_ident("self"));
    }
}
