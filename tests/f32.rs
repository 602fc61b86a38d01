//! The law in f32 against the law in f64, over the golden domain (docs/F32.md's table).
//!
//! f32 here is what the flight computer computes: quadtrack-scalar's f32 functions are pure f32
//! Rust and the square root is correctly rounded everywhere, so without FMA (the default build,
//! where `mul_add` does not fuse) the host gives the Cortex-M4F's bits; `benches/cortex-m/run`
//! measures the same table on the target against CasADi's f64 values.

mod common;
use common::*;
use quadtrack_generated::exact::step;

fn to32<const N: usize>(a: &[f64; N]) -> [f32; N] {
    a.map(|v| v as f32)
}

#[test]
fn f32_step_over_the_golden_domain() {
    let points = golden()["points"].as_array().unwrap();
    let names = step::OUTPUT_NAMES;
    let sizes = step::OUTPUT_SIZES;
    let mut worst = vec![(0.0_f64, 0.0_f64); names.len()]; // (relative to max(|b|, 1), absolute)
    for pt in points {
        let (x, r, p, fd) = inputs(pt);
        let b = step(&x, &r, &p, &fd).to_flat();
        let a = step(&to32(&x), &to32(&r), &to32(&p), &to32(&fd)).to_flat();
        let mut off = 0;
        for (k, s) in sizes.iter().enumerate() {
            let a64: Vec<f64> = a[off..off + s].iter().map(|&v| f64::from(v)).collect();
            let e = rel_inf(&a64, &b[off..off + s]);
            let abs = a64
                .iter()
                .zip(&b[off..off + s])
                .map(|(u, v)| (u - v).abs())
                .fold(0.0, f64::max);
            worst[k] = (worst[k].0.max(e), worst[k].1.max(abs));
            off += s;
        }
    }
    println!("| output | worst |f32 - f64|_inf / max(|f64|_inf, 1) | worst absolute |");
    println!("|---|---:|---:|");
    for (n, (e, a)) in names.iter().zip(&worst) {
        println!("| `{n}` | {e:.1e} | {a:.1e} |");
    }
    for (n, (e, _)) in names.iter().zip(&worst) {
        assert!(*e <= F32_TOL, "{n}: {e:e}");
    }
    // The errors are those of f32, not zero (the f32 path really ran in f32).
    assert!(worst.iter().any(|(e, _)| *e > 1e-8));
}

/// The f32 controller wraps the reference yaw by 4 pi before rounding to f32: far along a yaw
/// ramp (psid + 4 pi k up to 1.3e4 rad, where an f32 angle has a 1e-3 rad ulp) its outputs are
/// as close to f64 as at psid itself; the wrap changes no output of the f64 law (alpha_q keeps
/// its sign too).
#[test]
fn f32_controller_wraps_psid() {
    use quadtrack::{layout, Controller, Params, Precision, Variant};
    let c64 = Controller::new(Params::paper(), Variant::Exact).unwrap();
    let c32 = c64.with_precision(Precision::F32);
    let mut worst: f64 = 0.0;
    for pt in golden()["points"].as_array().unwrap().iter().take(40) {
        let (x, r, _, fd) = inputs(pt);
        for k in [0.0, 1.0, -7.0, 1000.0] {
            let mut rk = r;
            rk[layout::r::PSID] += 4.0 * std::f64::consts::PI * k;
            let (Ok(a), Ok(b)) = (c32.step_array(&x, &rk, &fd), c64.step_array(&x, &r, &fd)) else {
                continue;
            };
            let tau = rel_inf(a.tau.as_slice(), b.tau.as_slice());
            let q = rel_inf(a.alpha_q.as_slice(), b.alpha_q.as_slice());
            let f = (a.f - b.f).abs() / b.f.abs().max(1.0);
            worst = worst.max(tau).max(q).max(f);
        }
    }
    println!("f32 controller, psid + 4 pi k (k up to 1000): worst {worst:.1e} against f64 at psid");
    assert!(worst <= F32_TOL, "{worst:e}");
}
