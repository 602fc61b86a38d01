//! Shared helpers of the cross-crate tests (and of `benches/quadtrack.rs`): the golden vectors, a
//! name-indexed table of the generated functions, and the independent implementation's inputs.
#![allow(dead_code)]

use quadtrack_generated::layout;
use serde_json::Value;
use std::sync::OnceLock;

/// The law's inputs, sized by the generated layout.
pub type X = [f64; layout::x::SIZE];
pub type R = [f64; layout::r::SIZE];
pub type P = [f64; layout::p::SIZE];
pub type Fd = [f64; layout::f_d_hat::SIZE];

/// Tolerance of |f32 - f64|_inf / max(|f64|_inf, 1) per output of the law computed in f32: the
/// inputs are rounded to f32 (6e-8 relative) and the law amplifies input and rounding errors by
/// its condition numbers; alpha_omega_dot, which carries second derivatives of the saturations
/// divided by Delta^2, det G1 and Omega_3, reaches about 4e-6 at the golden points, as CasADi's
/// own C in f32 does on the M4F (BENCHMARKS.md, "Cortex-M4F and Cortex-M7"). 5e-5 (the
/// harness's F32_TOL) leaves a factor of about ten.
pub const F32_TOL: f64 = 5e-5;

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

pub type LawFn = fn(&X, &R, &P, &Fd) -> Evaluated;

macro_rules! law_fn {
    ($m:ident, $f:ident) => {
        (concat!(stringify!($m), "/", stringify!($f)), {
            fn call(x: &X, r: &R, p: &P, fd: &Fd) -> Evaluated {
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

/// The four law inputs of a golden point, under the layout's input names.
pub fn inputs(point: &Value) -> (X, R, P, Fd) {
    let i = &point["inputs"];
    (
        arr(&i[layout::x::NAME]),
        arr(&i[layout::r::NAME]),
        arr(&i[layout::p::NAME]),
        arr(&i[layout::f_d_hat::NAME]),
    )
}

/// `|a - b|_inf / max(|b|_inf, 1)`; infinite when an entry of either side is NaN (`f64::max`
/// would drop it, and a check would pass on a NaN), and a panic on a length mismatch (`zip` would
/// compare fewer entries).
pub fn rel_inf(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len(), "compared outputs differ in length");
    if a.iter().chain(b).any(|v| v.is_nan()) {
        return f64::INFINITY;
    }
    let d = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    let n = b.iter().map(|y| y.abs()).fold(1.0, f64::max);
    d / n
}

/// The independent implementation at the generated law's inputs, converted by meaning (it keeps
/// its own definitions on purpose): `quadtrack_verify::independent`, shared with the mutation
/// campaign. (Each test binary uses some of them.)
#[allow(unused_imports)]
pub use quadtrack_verify::independent::{
    flat as independent_flat, inputs as independent_inputs, Inputs as IndependentInputs,
};
