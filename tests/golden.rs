//! The generated Rust reproduces CasADi's own evaluation (the golden vectors of the build step):
//! |a - b|_inf <= 1e-12 max(|b|_inf, 1) per output, at every golden point, for every function.
//!
//! Why 1e-12: the emitted code performs CasADi's operations in CasADi's order, so the only
//! differences are the last bits of libm's transcendental functions (host libm vs CasADi's), propagated
//! through at most ~1000 operations with condition numbers of the law's order; the figure reached is
//! printed.

mod common;
use common::*;

#[test]
fn generated_functions_reproduce_casadi_golden_vectors() {
    let g = golden();
    let points = g["points"].as_array().unwrap();
    assert!(
        points.len() >= 200,
        "need >= 200 golden points, have {}",
        points.len()
    );
    let mut worst = (0.0_f64, String::new());
    let mut checked = 0;
    for pt in points {
        let (x, r, p, fd) = inputs(pt);
        for (key, fun) in law_functions() {
            let ev = fun(&x, &r, &p, &fd);
            let gold = &pt["outputs"][key];
            assert!(gold.is_object(), "golden point lacks {key}");
            for name in ev.names {
                let b = floats(&gold[*name]);
                let e = rel_inf(ev.get(name), &b);
                assert!(
                    e <= 1e-12,
                    "point {} {key}.{name}: rel err {e:e}\n got {:?}\nwant {:?}",
                    pt["id"],
                    ev.get(name),
                    b
                );
                if e > worst.0 {
                    worst = (e, format!("point {} {key}.{name}", pt["id"]));
                }
                checked += 1;
            }
        }
        // rotors takes (f, tau, p)
        let ri = &pt["rotors_inputs"];
        let o =
            quadtrack_generated::common::rotors(ri["f"].as_f64().unwrap(), &arr(&ri["tau"]), &p);
        let e = rel_inf(
            &o.rotors,
            &floats(&pt["outputs"]["common/rotors"]["rotors"]),
        );
        assert!(e <= 1e-12, "point {} rotors: {e:e}", pt["id"]);
    }
    println!(
        "golden: {checked} outputs checked, worst relative error {:e} at {}",
        worst.0, worst.1
    );
}

#[test]
fn golden_domain_is_the_documented_one() {
    let g = golden();
    let points = g["points"].as_array().unwrap();
    let sets: std::collections::BTreeSet<_> = points
        .iter()
        .map(|p| p["param_set"].as_str().unwrap())
        .collect();
    let refs: std::collections::BTreeSet<_> = points
        .iter()
        .map(|p| p["reference"].as_str().unwrap())
        .collect();
    assert_eq!(sets.len(), 2, "two parameter sets");
    assert_eq!(refs.len(), 2, "two references");
    let mut upside_down = 0;
    let mut q0_small = 0;
    for pt in points {
        let (x, ..) = inputs(pt);
        let om3 = floats(&pt["outputs"]["common/f"]["Omega"])[2];
        assert!(om3 > 0.0);
        assert!(pt["outputs"]["common/errors"]["det_G1"].as_f64().unwrap() > 0.0);
        // body z axis in earth frame: third column of R1(q); its z entry is q0^2 - q1^2 - q2^2 + q3^2
        let r33 = x[6] * x[6] - x[7] * x[7] - x[8] * x[8] + x[9] * x[9];
        upside_down += usize::from(r33 < -0.99);
        q0_small += usize::from(x[6].abs() < 1e-2);
        let vnorm = (x[3] * x[3] + x[4] * x[4] + x[5] * x[5]).sqrt();
        assert!(vnorm <= 5.0 + 1e-12);
    }
    assert!(upside_down >= 10, "upside-down attitudes: {upside_down}");
    assert!(q0_small >= 10, "q0 near 0: {q0_small}");
}
