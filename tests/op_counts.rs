//! Operation counts of every generated function, read from `generated/export/law.json` through the
//! emitter's own IR: CasADi's algorithm (after dead-code elimination only) and what the emitter
//! writes (after its default passes). `BENCHMARKS.md` quotes the table
//! ("Generated functions and op counts"):
//!
//! ```text
//! cargo test --release --test op_counts -- --nocapture
//! ```
//!
//! The test also checks that the passes never add arithmetic: a shared reciprocal replaces
//! divisions by multiplications, a fused `sin_cos` replaces two calls by one.
use quadtrack_emit::ir::{BinaryOp, Function, Instr, UnaryOp};
use quadtrack_emit::passes;

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
struct Counts {
    /// `mul`, `sq`
    mul: usize,
    /// `add`, `sub`, `twice`
    add: usize,
    /// fused `mul_add` (one multiplication and one addition)
    fma: usize,
    /// `div`
    div: usize,
    /// `inv` (one reciprocal)
    recip: usize,
    /// `sqrt`
    sqrt: usize,
    /// transcendental calls: tanh, sin, cos, tan, asin, acos, atan, atan2, exp, log, pow; a
    /// grouped call (`tanh_x4`, `sin_cos`, `sin_cos_x4`) counts once
    transcendental: usize,
    /// of which grouped calls, and the scalar calls they replace
    grouped: usize,
    lanes: usize,
    /// `neg`, `fabs`, `assign`
    other: usize,
    /// statements of the emitted body (every instruction but `output`)
    statements: usize,
}

fn count(f: &Function) -> Counts {
    let mut c = Counts::default();
    for instr in &f.body {
        if instr.is_statement() {
            c.statements += 1;
        }
        match instr {
            Instr::Unary { op, .. } if op.is_transcendental() => c.transcendental += 1,
            Instr::Unary { op, .. } => match op {
                UnaryOp::Sq => c.mul += 1,
                UnaryOp::Twice => c.add += 1,
                UnaryOp::Inv => c.recip += 1,
                UnaryOp::Sqrt => c.sqrt += 1,
                _ => c.other += 1, // neg, fabs, assign
            },
            Instr::Binary { op, .. } => match op {
                BinaryOp::Add | BinaryOp::Sub => c.add += 1,
                BinaryOp::Mul => c.mul += 1,
                BinaryOp::Div => c.div += 1,
                BinaryOp::Atan2 | BinaryOp::Pow | BinaryOp::ConstPow => c.transcendental += 1,
            },
            Instr::Powf { .. } => c.transcendental += 1,
            Instr::MulAdd { .. } => c.fma += 1,
            Instr::Lanes { res, .. } => {
                c.transcendental += 1;
                c.grouped += 1;
                c.lanes += res.iter().flatten().count();
            }
            Instr::Input { .. } | Instr::Output { .. } | Instr::Const { .. } => {}
        }
    }
    c
}

#[test]
fn op_counts_of_the_generated_functions() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/generated/export/law.json");
    let text = std::fs::read_to_string(path).expect("generated/export/law.json");
    let law = quadtrack_emit::parse::parse_export(&text).expect("export parses");
    let emitted = quadtrack_emit::compile(&text).expect("export compiles");
    let header = "| function | source | statements | mul | add | mul_add | div | recip | sqrt | transcendental calls (grouped: scalar calls replaced) | other |";
    println!("{header}\n|---|---|---|---|---|---|---|---|---|---|---|");
    for (raw, out) in law.functions.iter().zip(&emitted.functions) {
        assert_eq!(raw.path(), out.path());
        let base = passes::eliminate_dead_code(passes::lower_pow(raw.clone()).expect("lower-pow"));
        let (a, b) = (count(&base), count(out));
        for (source, c) in [("CasADi", a), ("emitted", b)] {
            let calls = if c.grouped > 0 {
                format!("{} ({}: {})", c.transcendental, c.grouped, c.lanes)
            } else {
                c.transcendental.to_string()
            };
            println!(
                "| `{}` | {source} | {} | {} | {} | {} | {} | {} | {} | {calls} | {} |",
                raw.path(),
                c.statements,
                c.mul,
                c.add,
                c.fma,
                c.div,
                c.recip,
                c.sqrt,
                c.other
            );
        }
        // The passes trade divisions for one reciprocal and multiplications, and pairs of calls
        // for one; they never add libm calls or divisions.
        assert!(
            b.div + b.recip <= a.div + a.recip,
            "{}: {a:?} -> {b:?}",
            raw.path()
        );
        assert_eq!(
            b.transcendental - b.grouped + b.lanes,
            a.transcendental,
            "{}: every scalar call is kept or in one lane",
            raw.path()
        );
        assert_eq!(b.sqrt, a.sqrt, "{}", raw.path());
        // A fused mul_add is one of each; reassociation keeps n - 1 operations for n terms.
        assert!(b.add + b.fma <= a.add, "{}", raw.path());
        assert!(
            b.mul + b.fma <= a.mul + (a.div - b.div),
            "{}: {a:?} -> {b:?}",
            raw.path()
        );
    }
}
