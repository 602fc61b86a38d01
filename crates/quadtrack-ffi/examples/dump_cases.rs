//! Writes the C test's cases: at every golden point, the inputs and what the Rust API commands
//! (a fresh controller, one step, state feedback), one line per point:
//! `p[QT_P_SIZE] x[QT_X_SIZE] r[QT_R_SIZE] status f tau[3] rotors[4]` with floats printed so that
//! they round-trip (`{:?}` of f64). Usage: `cargo run -p quadtrack-ffi --example dump_cases > cases.txt`.

use quadtrack::flight::{FlightController, Measurement, Options, Status};
use quadtrack::layout::{p, r, x};
use quadtrack::Params;

fn arr<const N: usize>(v: &serde_json::Value) -> [f64; N] {
    let a: Vec<f64> = v
        .as_array()
        .expect("an array")
        .iter()
        .map(|e| e.as_f64().expect("a number"))
        .collect();
    a.try_into().expect("the layout's size")
}

fn main() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../generated/golden/golden.json"
    );
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).expect("golden.json")).unwrap();
    let mut out = String::new();
    for pt in doc["points"].as_array().unwrap() {
        let inp = &pt["inputs"];
        let (pa, xa, ra) = (
            arr::<{ p::SIZE }>(&inp["p"]),
            arr::<{ x::SIZE }>(&inp["x"]),
            arr::<{ r::SIZE }>(&inp["r"]),
        );
        let mut fc = FlightController::<f64>::new(&Params::from_array(pa), &Options::new(1e-3))
            .expect("golden parameters are valid");
        let m = Measurement { x: xa };
        let s = fc.step(&m, &ra);
        let code = match s.status {
            Status::Ok => 0,
            Status::Saturated => 1,
            Status::Fallback(_) => 2,
        };
        let c = s.command;
        let nums: Vec<String> = pa
            .iter()
            .chain(&xa)
            .chain(&ra)
            .map(|v| format!("{v:?}"))
            .chain([code.to_string(), format!("{:?}", c.f)])
            .chain(c.tau.iter().chain(&c.rotors).map(|v| format!("{v:?}")))
            .collect();
        out.push_str(&nums.join(" "));
        out.push('\n');
    }
    print!("{out}");
}
