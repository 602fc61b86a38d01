//! Shared helpers of the cross-crate tests: the golden vectors and a name-indexed table of the
//! generated functions.
#![allow(dead_code)]

use serde_json::Value;
use std::sync::OnceLock;

/// One generated function evaluated in f64: its flat outputs with their names and sizes.
pub struct Evaluated {
    pub values: Vec<f64>,
    pub names: &'static [&'static str],
    pub sizes: &'static [usize],
}

impl Evaluated {
    /// The entries of one named output.
    pub fn get(&self, name: &str) -> &[f64] {
        let mut off = 0;
        for (n, s) in self.names.iter().zip(self.sizes) {
            if *n == name {
                return &self.values[off..off + s];
            }
            off += s;
        }
        panic!("no output {name}");
    }
}

pub type LawFn = fn(&[f64; 13], &[f64; 18], &[f64; 18], &[f64; 3]) -> Evaluated;

macro_rules! law_fn {
    ($m:ident, $f:ident) => {
        (concat!(stringify!($m), "/", stringify!($f)), {
            fn call(x: &[f64; 13], r: &[f64; 18], p: &[f64; 18], fd: &[f64; 3]) -> Evaluated {
                let o = quadtrack_generated::$m::$f(x, r, p, fd);
                Evaluated {
                    values: o.to_flat().to_vec(),
                    names: &quadtrack_generated::$m::$f::OUTPUT_NAMES,
                    sizes: &quadtrack_generated::$m::$f::OUTPUT_SIZES,
                }
            }
            call as LawFn
        })
    };
}

/// Every generated function of the four law inputs, by `module/name`.
pub fn law_functions() -> Vec<(&'static str, LawFn)> {
    vec![
        law_fn!(common, errors),
        law_fn!(common, f),
        law_fn!(common, alpha_eta2),
        law_fn!(common, alpha_q),
        law_fn!(common, chi),
        law_fn!(common, alpha_omega),
        law_fn!(exact, alpha_omega_dot),
        law_fn!(exact, tau),
        law_fn!(exact, step),
        law_fn!(paper, alpha_omega_dot),
        law_fn!(paper, tau),
        law_fn!(paper, step),
    ]
}

/// The golden vectors written by the build step (CasADi's own evaluation).
pub fn golden() -> &'static Value {
    static G: OnceLock<Value> = OnceLock::new();
    G.get_or_init(|| {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/generated/golden/golden.json");
        let text = std::fs::read_to_string(path)
            .expect("generated/golden/golden.json (run codegen/regen)");
        serde_json::from_str(&text).expect("golden.json parses")
    })
}

pub fn floats(v: &Value) -> Vec<f64> {
    match v {
        Value::Array(a) => a.iter().map(|x| x.as_f64().expect("number")).collect(),
        x => vec![x.as_f64().expect("number")],
    }
}

pub fn arr<const N: usize>(v: &Value) -> [f64; N] {
    floats(v).try_into().expect("length")
}

/// The four law inputs of a golden point.
pub fn inputs(point: &Value) -> ([f64; 13], [f64; 18], [f64; 18], [f64; 3]) {
    let i = &point["inputs"];
    (arr(&i["x"]), arr(&i["r"]), arr(&i["p"]), arr(&i["F_d_hat"]))
}

/// |a - b|_inf / max(|b|_inf, 1).
pub fn rel_inf(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    let d = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    let n = b.iter().map(|y| y.abs()).fold(1.0, f64::max);
    d / n
}

/// Paper parameters p (Section 6).
pub const PAPER_P: [f64; 18] = [
    0.5, 9.81, 0.25, 0.05, 5e-3, 5e-3, 9e-3, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 5.0, 10.0, 10.0, 10.0,
    0.5,
];

/// The paper's helix reference r(t) (Section 6), derivatives analytic.
pub fn paper_reference(t: f64) -> [f64; 18] {
    let (s, c) = (0.01 * t).sin_cos();
    [
        10.0 * s,
        10.0 * c,
        0.1 * t,
        0.1 * c,
        -0.1 * s,
        0.1,
        -1e-3 * s,
        -1e-3 * c,
        0.0,
        -1e-5 * c,
        1e-5 * s,
        0.0,
        1e-7 * s,
        1e-7 * c,
        0.0,
        0.01 * t,
        0.01,
        0.0,
    ]
}
