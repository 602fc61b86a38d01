//! Passes 3..: IR -> IR rewrites of one [`Function`].
//!
//! Every pass has the type [`Pass`] and must keep the body valid in the sense of
//! [`check_body`]; [`run_passes`] checks that after each pass, so a broken pass is reported as an
//! internal error naming it rather than as wrong code. To add an optimisation, write it as a
//! [`Pass`], unit-test it, and add it to [`DEFAULT_PASSES`] before the last `dead-code`, which
//! then removes what the rewrite left unused.
//!
//! The default chain: [`lower_pow`], [`eliminate_dead_code`], [`shared_reciprocals`] (one
//! `1/d` per repeated divisor), [`group_calls`] (independent `tanh` into `S::tanh_x4`, `sin`/`cos`
//! pairs into `S::sin_cos` / `S::sin_cos_x4`), [`eliminate_dead_code`],
//! [`crate::latency::reassociate`] (sums and products regrouped for a shorter critical path),
//! [`eliminate_dead_code`], [`fuse_mul_add`] (single-use products into `S::mul_add`),
//! [`eliminate_dead_code`].

use std::collections::{HashMap, HashSet};

use crate::error::{Error, Result};
use crate::ir::{BinaryOp, Function, Instr, LaneFn, Law, Slot, UnaryOp, MAX_LANES};
use crate::validate::check_body;

/// An IR -> IR pass over one function.
pub type Pass = fn(Function) -> Result<Function>;

/// The passes the emitter runs, in order, with the names errors use.
///
/// `dead-code` runs first as well, so that the rewrites only count live uses.
pub const DEFAULT_PASSES: &[(&str, Pass)] = &[
    ("lower-pow", lower_pow),
    ("dead-code", dead_code_pass),
    ("shared-recip", shared_reciprocals_pass),
    ("group-calls", group_calls_pass),
    ("dead-code", dead_code_pass),
    ("reassociate", reassociate_pass),
    ("dead-code", dead_code_pass),
    ("fuse-mul-add", fuse_mul_add_pass),
    ("dead-code", dead_code_pass),
];

/// Runs `passes` in order on every function of the law, checking the body after each.
///
/// # Errors
///
/// Whatever a pass returns, or [`Error::Internal`] when a pass leaves an invalid body.
pub fn run_passes(law: Law, passes: &[(&str, Pass)]) -> Result<Law> {
    let mut out = Vec::with_capacity(law.functions.len());
    for mut f in law.functions {
        for (name, pass) in passes {
            f = pass(f)?;
            check_body(&f)
                .map_err(|e| Error::Internal(format!("pass {name} left an invalid body: {e}")))?;
        }
        out.push(f);
    }
    Ok(Law {
        functions: out,
        ..law
    })
}

/// Turns `pow`/`constpow` whose exponent is a constant slot (directly or through `assign`) into
/// [`Instr::Powf`], which the emitter writes as `S::powf(a, c)`. The constant itself stays in the
/// body; dead-code elimination removes it when nothing else reads it.
///
/// Run it before passes that renumber instructions: its error gives the instruction index of the
/// export.
///
/// # Errors
///
/// [`Error::Instruction`] for a `pow` whose exponent is not a constant (the generated code
/// supports constant exponents only).
pub fn lower_pow(mut f: Function) -> Result<Function> {
    let path = f.path();
    let mut consts: HashMap<usize, f64> = HashMap::new();
    for (index, instr) in f.body.iter_mut().enumerate() {
        match *instr {
            Instr::Const { res, value } => {
                consts.insert(res, value);
            }
            Instr::Unary {
                op: UnaryOp::Assign,
                res,
                arg,
            } => {
                if let Some(&v) = consts.get(&arg) {
                    consts.insert(res, v);
                }
            }
            Instr::Binary {
                op: op @ (BinaryOp::Pow | BinaryOp::ConstPow),
                res,
                lhs,
                rhs,
            } => {
                let exponent = *consts.get(&rhs).ok_or_else(|| {
                    Error::instr(
                        &path,
                        index,
                        format!(
                            "the exponent of {} (slot {rhs}) is not a const slot; quadtrack-emit emits \
                             constant exponents only (S::powf)",
                            crate::ir::Op::Binary(op).name()
                        ),
                    )
                })?;
                *instr = Instr::Powf {
                    res,
                    base: lhs,
                    exponent,
                };
            }
            _ => {}
        }
    }
    Ok(f)
}

/// One reciprocal per repeated denominator: for every slot `d` that is the divisor of two or
/// more `div` instructions, inserts `inv = 1 / d` (an `inv` instruction, emitted `S::recip(d)`)
/// just before the first of them and rewrites each `a / d` into `a * inv`. Divisions by a slot
/// used once are left alone.
///
/// CasADi's graph of the law divides by a few quantities many times (Delta, Delta^2, |Omega|,
/// m, ...): in `exact::step`, 98 of the 101 divisions go to 11 slots, which become 11
/// reciprocals and 98 multiplications. A division costs several multiplications of latency and
/// throughput (and does not pipeline as well).
///
/// It changes rounding: `a * (1/d)` is within about 1.5 ulp of the correctly rounded `a / d`,
/// not equal to it. The golden test (`tests/golden.rs`, `|a - b|_inf <= 1e-12 max(|b|_inf, 1)`
/// against CasADi's own evaluation) still passes; the worst error it reports (about 4e-15) is in
/// this crate's README. Signs are preserved exactly (`(-a) * inv == -(a * inv)`), so identities
/// that hold bit for bit under `q -> -q` still do.
///
/// Slots for the reciprocals come from [`Function::fresh_slot`]; the pass is idempotent (the
/// rewritten divisions are gone).
pub fn shared_reciprocals(mut f: Function) -> Function {
    let mut uses: HashMap<usize, usize> = HashMap::new();
    for instr in &f.body {
        if let Instr::Binary {
            op: BinaryOp::Div,
            rhs,
            ..
        } = *instr
        {
            *uses.entry(rhs).or_insert(0) += 1;
        }
    }
    if uses.values().all(|&n| n < 2) {
        return f;
    }
    let mut next = f.fresh_slot();
    let mut recip: HashMap<usize, usize> = HashMap::new();
    let mut body = Vec::with_capacity(f.body.len() + uses.len());
    for instr in f.body {
        match instr {
            Instr::Binary {
                op: BinaryOp::Div,
                res,
                lhs,
                rhs,
            } if uses[&rhs] >= 2 => {
                let inv = *recip.entry(rhs).or_insert_with(|| {
                    let slot = next;
                    next += 1;
                    body.push(Instr::Unary {
                        op: UnaryOp::Inv,
                        res: slot,
                        arg: rhs,
                    });
                    slot
                });
                body.push(Instr::Binary {
                    op: BinaryOp::Mul,
                    res,
                    lhs,
                    rhs: inv,
                });
            }
            other => body.push(other),
        }
    }
    f.body = body;
    f
}

fn shared_reciprocals_pass(f: Function) -> Result<Function> {
    Ok(shared_reciprocals(f))
}

/// Groups independent calls of the same elementwise function into one [`Instr::Lanes`]:
/// `tanh` into `S::tanh_x4` (two to four lanes), and `sin`/`cos` of the same argument into
/// one lane of `S::sin_cos` (one lane: the fused pair) or `S::sin_cos_x4` (two to four).
///
/// libm calls are most of the law's cost (in `exact::step`: 6 `tanh`, 6 `sin` and 6 `cos` of 6
/// arguments, one `asin`, one `atan`, against about 900 arithmetic operations). `f64` evaluates
/// the `_x4` methods as one `wide::f64x4` call, which costs about as much as one scalar call,
/// and a call also forces every live floating-point value out of registers (the System V ABI
/// saves none), so fewer calls mean fewer spills too.
///
/// How lanes are chosen: each call gets a *level*, 0 when its argument depends on no other call
/// of the same kind, else one more than the highest level among the calls it depends on
/// (through any chain of instructions). Calls of one level are independent of each other, and a
/// group only depends on groups of lower levels, so grouping them, in body order and at most
/// [`MAX_LANES`] at a time, never creates a cycle. In `exact::step` this gives
/// `tanh(eta1e)` (3 lanes), `tanh(v1e)` (3 lanes), `sin_cos(psid)` with `sin_cos(psid/2)`, and
/// `sin_cos` of `alpha_phi`, `alpha_theta` and their halves (4 lanes).
///
/// Where the group goes: the instructions between its first and its last member are split into
/// those that (transitively) read a member's result, which move after the group in their order,
/// and the rest, which stay before it in their order; the members themselves are replaced by the
/// group. Every instruction still reads only slots written before it.
///
/// A level with a single `tanh` is left alone; a single `sin` or `cos` without its partner too.
/// Rounding: `f64`'s `_x4` methods are within 3 ulp of std's functions (tested in
/// `quadtrack-scalar`), so results move in the last bits; the golden test still passes at
/// 1e-12, and this crate's README has the worst error it reports.
pub fn group_calls(f: Function) -> Function {
    let f = group_kind(f, LaneFn::Tanh);
    group_kind(f, LaneFn::SinCos)
}

/// One lane to be: the argument, and the result slots of the calls it replaces
/// (`[tanh]`, or `[sin, cos]` with either missing).
struct Lane {
    arg: Slot,
    res: Vec<Option<Slot>>,
}

fn lane_of(instr: &Instr, func: LaneFn) -> Option<(Slot, usize, Slot)> {
    let Instr::Unary { op, res, arg } = *instr else {
        return None;
    };
    match (op, func) {
        (UnaryOp::Tanh, LaneFn::Tanh) | (UnaryOp::Sin, LaneFn::SinCos) => Some((arg, 0, res)),
        (UnaryOp::Cos, LaneFn::SinCos) => Some((arg, 1, res)),
        _ => None,
    }
}

fn group_kind(mut f: Function, func: LaneFn) -> Function {
    // The lanes, in body order of their first call.
    let mut lanes: Vec<Lane> = Vec::new();
    let mut lane_by_arg: HashMap<Slot, usize> = HashMap::new();
    for instr in &f.body {
        if let Some((arg, pos, res)) = lane_of(instr, func) {
            let k = *lane_by_arg.entry(arg).or_insert_with(|| {
                lanes.push(Lane {
                    arg,
                    res: vec![None; func.results_per_lane()],
                });
                lanes.len() - 1
            });
            if lanes[k].res[pos].is_some() {
                continue; // the same call twice (the export is CSE'd; keep it as it is)
            }
            lanes[k].res[pos] = Some(res);
        }
    }
    // Levels: the highest level of the lanes each slot depends on, through the body.
    let mut slot_level: HashMap<Slot, Option<usize>> = HashMap::new(); // level of lanes above
    let mut lane_level = vec![0usize; lanes.len()];
    let mut lane_of_res: HashMap<Slot, usize> = HashMap::new();
    for (k, lane) in lanes.iter().enumerate() {
        for r in lane.res.iter().flatten() {
            lane_of_res.insert(*r, k);
        }
    }
    let mut lane_started = vec![false; lanes.len()];
    for instr in &f.body {
        let above = instr
            .args()
            .filter_map(|a| slot_level.get(&a).copied().flatten())
            .max();
        for r in instr.results() {
            if let Some(&k) = lane_of_res.get(&r) {
                if !lane_started[k] {
                    lane_started[k] = true;
                    lane_level[k] = above.map_or(0, |l| l + 1);
                }
                slot_level.insert(r, Some(lane_level[k]));
            } else {
                slot_level.insert(r, above);
            }
        }
    }
    // Groups: lanes of one level, in order, MAX_LANES at a time.
    let mut by_level: Vec<Vec<usize>> = Vec::new();
    for (k, lane) in lanes.iter().enumerate() {
        let worth = match func {
            LaneFn::Tanh => true,
            LaneFn::SinCos => lane.res.iter().all(Option::is_some),
        };
        if !worth {
            continue;
        }
        let l = lane_level[k];
        if by_level.len() <= l {
            by_level.resize(l + 1, Vec::new());
        }
        by_level[l].push(k);
    }
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for level in by_level {
        let mut rest: &[usize] = &level;
        // Singles that are not worth a lanes call are dropped below.
        while !rest.is_empty() {
            let n = rest.len().min(MAX_LANES);
            groups.push(rest[..n].to_vec());
            rest = &rest[n..];
        }
    }
    groups.retain(|g| match func {
        LaneFn::Tanh => g.len() >= 2,
        LaneFn::SinCos => true, // a complete pair: one sin_cos call instead of two
    });
    for g in groups {
        let members: Vec<&Lane> = g.iter().map(|&k| &lanes[k]).collect();
        let args: Vec<Slot> = members.iter().map(|l| l.arg).collect();
        let res: Vec<Option<Slot>> = members.iter().flat_map(|l| l.res.clone()).collect();
        let calls: HashSet<Slot> = members
            .iter()
            .flat_map(|l| l.res.iter().flatten().copied())
            .collect();
        f.body = place_group(f.body, Instr::Lanes { func, args, res }, &calls);
    }
    f
}

/// Replaces the instructions writing `calls` by `group`, moving what reads their results (in the
/// window between the first and the last of them) after it.
fn place_group(body: Vec<Instr>, group: Instr, calls: &HashSet<Slot>) -> Vec<Instr> {
    let is_member = |i: &Instr| i.res().is_some_and(|r| calls.contains(&r));
    let lo = body.iter().position(is_member);
    let hi = body.iter().rposition(is_member);
    let (Some(lo), Some(hi)) = (lo, hi) else {
        return body;
    };
    let mut down: HashSet<Slot> = calls.clone();
    let mut out = Vec::with_capacity(body.len());
    let mut before = Vec::new();
    let mut after = Vec::new();
    let mut it = body.into_iter();
    out.extend(it.by_ref().take(lo));
    for instr in it.by_ref().take(hi - lo + 1) {
        if is_member(&instr) {
            continue;
        }
        if instr.args().any(|a| down.contains(&a)) {
            down.extend(instr.results());
            after.push(instr);
        } else {
            before.push(instr);
        }
    }
    out.extend(before);
    out.push(group);
    out.extend(after);
    out.extend(it);
    out
}

fn group_calls_pass(f: Function) -> Result<Function> {
    Ok(group_calls(f))
}

/// Fuses a multiplication into the addition or subtraction that is its only use:
/// `t = a * b; u = t + c` becomes `u = S::mul_add(a, b, c)`, `t - c` becomes
/// `S::mul_add(a, b, -c)` and `c - t` becomes `S::mul_add(-a, b, c)` ([`Instr::MulAdd`]);
/// `sq(a)` counts as `a * a`. Where both operands are such products, the first is fused (the
/// other stays a multiplication, and may fuse into a later addition). A product with two or more
/// uses is left alone, so the pass never computes a product twice; the dead multiplications are
/// removed by the `dead-code` pass after it.
///
/// About 300 of the law's 1000 operations in `exact::step` are such pairs. Where the target has
/// FMA (`-C target-cpu=native` on current x86-64, aarch64), `S::mul_add` is one instruction
/// and one rounding, as gcc's default `-ffp-contract=fast` does for CasADi's C; elsewhere it is
/// the multiplication and the addition, so the generated code is then the same as without the
/// pass (see `quadtrack_scalar::Scalar::mul_add`).
///
/// Rounding: a fused result is the exact `a * b + c` rounded once, so it differs from the
/// unfused one by at most an ulp of the product; the golden test (1e-12) bounds what that does
/// to the outputs. The negations are exact, so `q -> -q` identities that hold bit for bit still
/// do.
pub fn fuse_mul_add(mut f: Function) -> Function {
    let uses = f.use_counts();
    // Single-use products: slot -> (a, b).
    let mut products: HashMap<Slot, (Slot, Slot)> = HashMap::new();
    for instr in &f.body {
        let (res, a, b) = match *instr {
            Instr::Binary {
                op: BinaryOp::Mul,
                res,
                lhs,
                rhs,
            } => (res, lhs, rhs),
            Instr::Unary {
                op: UnaryOp::Sq,
                res,
                arg,
            } => (res, arg, arg),
            _ => continue,
        };
        if uses.get(&res) == Some(&1) {
            products.insert(res, (a, b));
        }
    }
    for instr in &mut f.body {
        let Instr::Binary { op, res, lhs, rhs } = *instr else {
            continue;
        };
        let fused = match op {
            BinaryOp::Add | BinaryOp::Sub => {
                if let Some(&(a, b)) = products.get(&lhs) {
                    Some((a, b, rhs, false, op == BinaryOp::Sub, lhs))
                } else {
                    products
                        .get(&rhs)
                        .map(|&(a, b)| (a, b, lhs, op == BinaryOp::Sub, false, rhs))
                }
            }
            _ => None,
        };
        if let Some((a, b, c, neg_product, neg_addend, product)) = fused {
            // Its one use is this instruction: it cannot fuse twice (`t + t` reads it twice).
            products.remove(&product);
            *instr = Instr::MulAdd {
                res,
                a,
                b,
                c,
                neg_product,
                neg_addend,
            };
        }
    }
    f
}

fn reassociate_pass(f: Function) -> Result<Function> {
    Ok(crate::latency::reassociate(f))
}

fn fuse_mul_add_pass(f: Function) -> Result<Function> {
    Ok(fuse_mul_add(f))
}

/// Removes every instruction whose result no output depends on, keeping the order of the rest.
/// `output` instructions are always kept; a `lanes` instruction is kept when one of its results
/// is live, and its dead results become `None` (emitted `_`).
pub fn eliminate_dead_code(mut f: Function) -> Function {
    let mut live: HashSet<usize> = HashSet::new();
    let mut keep = vec![false; f.body.len()];
    for (index, instr) in f.body.iter_mut().enumerate().rev() {
        let needed = match instr {
            Instr::Output { .. } => true,
            Instr::Lanes { res, .. } => {
                for r in res.iter_mut() {
                    if r.is_some_and(|slot| !live.contains(&slot)) {
                        *r = None;
                    }
                }
                res.iter().any(Option::is_some)
            }
            _ => instr.results().any(|r| live.contains(&r)),
        };
        if needed {
            keep[index] = true;
            live.extend(instr.args());
        }
    }
    let mut flags = keep.into_iter();
    f.body.retain(|_| flags.next().unwrap_or(true));
    f
}

fn dead_code_pass(f: Function) -> Result<Function> {
    Ok(eliminate_dead_code(f))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ir::Port;

    fn func(body: Vec<Instr>) -> Function {
        Function {
            module: "common".into(),
            name: "f".into(),
            doc: String::new(),
            equations: vec![],
            inputs: vec![Port::plain("x", 2, "")],
            outputs: vec![Port::plain("y", 1, "")],
            n_instructions: body.len(),
            body,
        }
    }

    #[test]
    fn dead_code_is_removed_in_order() {
        let f = func(vec![
            Instr::Input {
                res: 0,
                input: 0,
                nz: 0,
            },
            Instr::Input {
                res: 1,
                input: 0,
                nz: 1,
            }, // dead
            Instr::Const { res: 2, value: 2.0 },
            Instr::Unary {
                op: UnaryOp::Sin,
                res: 3,
                arg: 1,
            }, // dead (reads dead 1)
            Instr::Binary {
                op: BinaryOp::Mul,
                res: 4,
                lhs: 0,
                rhs: 2,
            },
            Instr::Unary {
                op: UnaryOp::Cos,
                res: 5,
                arg: 4,
            }, // dead
            Instr::Output {
                arg: 4,
                output: 0,
                nz: 0,
            },
        ]);
        let g = eliminate_dead_code(f.clone());
        assert_eq!(
            g.body,
            vec![
                f.body[0].clone(),
                f.body[2].clone(),
                f.body[4].clone(),
                f.body[6].clone()
            ]
        );
        check_body(&g).unwrap();
        // Idempotent, and metadata untouched.
        assert_eq!(eliminate_dead_code(g.clone()), g);
        assert_eq!(g.n_instructions, 7);
    }

    #[test]
    fn pow_with_const_exponent_is_lowered() {
        let f = func(vec![
            Instr::Input {
                res: 0,
                input: 0,
                nz: 0,
            },
            Instr::Const { res: 1, value: 1.5 },
            Instr::Unary {
                op: UnaryOp::Assign,
                res: 2,
                arg: 1,
            },
            Instr::Binary {
                op: BinaryOp::ConstPow,
                res: 3,
                lhs: 0,
                rhs: 1,
            },
            Instr::Binary {
                op: BinaryOp::Pow,
                res: 4,
                lhs: 3,
                rhs: 2,
            },
            Instr::Output {
                arg: 4,
                output: 0,
                nz: 0,
            },
        ]);
        let g = lower_pow(f).unwrap();
        assert_eq!(
            g.body[3],
            Instr::Powf {
                res: 3,
                base: 0,
                exponent: 1.5
            }
        );
        assert_eq!(
            g.body[4],
            Instr::Powf {
                res: 4,
                base: 3,
                exponent: 1.5
            }
        );
        // The constant is now dead.
        let h = eliminate_dead_code(g);
        assert_eq!(h.body.len(), 4);
    }

    #[test]
    fn pow_with_variable_exponent_is_an_error() {
        let f = func(vec![
            Instr::Input {
                res: 0,
                input: 0,
                nz: 0,
            },
            Instr::Input {
                res: 1,
                input: 0,
                nz: 1,
            },
            Instr::Binary {
                op: BinaryOp::Pow,
                res: 2,
                lhs: 0,
                rhs: 1,
            },
            Instr::Output {
                arg: 2,
                output: 0,
                nz: 0,
            },
        ]);
        let msg = lower_pow(f).unwrap_err().to_string();
        assert!(
            msg.contains("common::f, instruction 2") && msg.contains("not a const slot"),
            "{msg}"
        );
    }

    fn input(res: usize, nz: usize) -> Instr {
        Instr::Input { res, input: 0, nz }
    }
    fn div(res: usize, lhs: usize, rhs: usize) -> Instr {
        Instr::Binary {
            op: BinaryOp::Div,
            res,
            lhs,
            rhs,
        }
    }
    fn mul(res: usize, lhs: usize, rhs: usize) -> Instr {
        Instr::Binary {
            op: BinaryOp::Mul,
            res,
            lhs,
            rhs,
        }
    }
    fn out(arg: usize, nz: usize) -> Instr {
        Instr::Output { arg, output: 0, nz }
    }

    #[test]
    fn repeated_denominators_get_one_reciprocal() {
        let mut f = func(vec![
            input(0, 0),
            input(1, 1),
            Instr::Const { res: 2, value: 3.0 },
            div(3, 0, 1), // x0 / x1
            div(4, 2, 0), // 3 / x0: x0 is a divisor once, left alone
            div(5, 3, 1), // (x0 / x1) / x1
            Instr::Binary {
                op: BinaryOp::Add,
                res: 6,
                lhs: 4,
                rhs: 5,
            },
            out(6, 0),
        ]);
        f.outputs[0].size = 1;
        let g = shared_reciprocals(f.clone());
        assert_eq!(
            g.body,
            vec![
                input(0, 0),
                input(1, 1),
                Instr::Const { res: 2, value: 3.0 },
                Instr::Unary {
                    op: UnaryOp::Inv,
                    res: 7,
                    arg: 1
                },
                mul(3, 0, 7),
                div(4, 2, 0),
                mul(5, 3, 7),
                f.body[6].clone(),
                out(6, 0),
            ]
        );
        check_body(&g).unwrap();
        // Idempotent; nothing to do without a repeated divisor.
        assert_eq!(shared_reciprocals(g.clone()), g);
        let h = func(vec![input(0, 0), input(1, 1), div(2, 0, 1), out(2, 0)]);
        assert_eq!(shared_reciprocals(h.clone()), h);
        // Same values up to rounding: x0 = 1.3, x1 = 0.7.
        let (x0, x1) = (1.3_f64, 0.7_f64);
        let exact = 3.0 / x0 + (x0 / x1) / x1;
        let inv = 1.0 / x1;
        let rewritten = 3.0 / x0 + (x0 * inv) * inv;
        assert!((exact - rewritten).abs() <= 4.0 * f64::EPSILON * exact.abs());
    }

    #[test]
    fn default_passes_share_reciprocals_of_live_divisions_only() {
        // x0 / x1 twice, but one of them is dead: no reciprocal.
        let f = func(vec![
            input(0, 0),
            input(1, 1),
            div(2, 0, 1),
            div(3, 2, 1), // dead
            out(2, 0),
        ]);
        let law = Law {
            format_version: crate::FORMAT_VERSION,
            generator: String::new(),
            casadi_version: String::new(),
            regenerate: String::new(),
            options: vec![],
            layout: vec![],
            functions: vec![f],
        };
        let g = run_passes(law, DEFAULT_PASSES).unwrap();
        assert_eq!(
            g.functions[0].body,
            vec![input(0, 0), input(1, 1), div(2, 0, 1), out(2, 0)]
        );
    }

    fn un(op: UnaryOp, res: usize, arg: usize) -> Instr {
        Instr::Unary { op, res, arg }
    }
    fn add(res: usize, lhs: usize, rhs: usize) -> Instr {
        Instr::Binary {
            op: BinaryOp::Add,
            res,
            lhs,
            rhs,
        }
    }

    #[test]
    fn independent_tanh_calls_share_one_lanes_call_by_level() {
        // t2 = tanh(x0), t3 = tanh(x1) are independent (level 0); s4 = t2 + x1 and
        // t5 = tanh(s4) depends on t2 (level 1); t6 = tanh(x2) is level 0 again.
        let mut f = func(vec![
            input(0, 0),
            input(1, 1),
            un(UnaryOp::Tanh, 2, 0),
            add(4, 2, 1),
            un(UnaryOp::Tanh, 5, 4),
            un(UnaryOp::Tanh, 3, 1),
            input(7, 2),
            un(UnaryOp::Tanh, 6, 7),
            add(8, 5, 3),
            add(9, 8, 6),
            out(9, 0),
        ]);
        f.inputs[0].size = 3;
        let g = group_calls(f.clone());
        check_body(&g).unwrap();
        // Level 0 (x0, x1, x2) is one call, placed after its last member; what read t2 in
        // between (s4, tanh(s4)) moved after it. tanh(s4) is alone on level 1 and stays.
        assert_eq!(
            g.body,
            vec![
                input(0, 0),
                input(1, 1),
                input(7, 2),
                Instr::Lanes {
                    func: LaneFn::Tanh,
                    args: vec![0, 1, 7],
                    res: vec![Some(2), Some(3), Some(6)],
                },
                add(4, 2, 1),
                un(UnaryOp::Tanh, 5, 4),
                add(8, 5, 3),
                add(9, 8, 6),
                out(9, 0),
            ]
        );
        assert_eq!(group_calls(g.clone()), g, "idempotent");
        // Nothing to group: one tanh per level.
        let h = func(vec![
            input(0, 0),
            un(UnaryOp::Tanh, 1, 0),
            un(UnaryOp::Tanh, 2, 1),
            out(2, 0),
        ]);
        assert_eq!(group_calls(h.clone()), h);
    }

    #[test]
    fn sin_and_cos_pairs_fuse_and_group() {
        // sin/cos of x0 (level 0), of x1 (level 0), of a = asin(sin x0) (level 1, alone: fused
        // pair), and a lone sin of x1 * x1 (not fused: no cos).
        let f = func(vec![
            input(0, 0),
            input(1, 1),
            un(UnaryOp::Sin, 2, 0),
            un(UnaryOp::Asin, 3, 2),
            un(UnaryOp::Cos, 4, 0),
            un(UnaryOp::Cos, 5, 1),
            un(UnaryOp::Sin, 6, 1),
            un(UnaryOp::Sin, 7, 3),
            un(UnaryOp::Cos, 8, 3),
            Instr::Binary {
                op: BinaryOp::Mul,
                res: 9,
                lhs: 1,
                rhs: 1,
            },
            un(UnaryOp::Sin, 10, 9),
            add(11, 4, 5),
            add(12, 11, 6),
            add(13, 12, 7),
            add(14, 13, 8),
            add(15, 14, 10),
            out(15, 0),
        ]);
        let g = group_calls(f);
        check_body(&g).unwrap();
        assert_eq!(
            g.body[..6],
            [
                input(0, 0),
                input(1, 1),
                Instr::Lanes {
                    func: LaneFn::SinCos,
                    args: vec![0, 1],
                    res: vec![Some(2), Some(4), Some(6), Some(5)],
                },
                un(UnaryOp::Asin, 3, 2),
                Instr::Lanes {
                    func: LaneFn::SinCos,
                    args: vec![3],
                    res: vec![Some(7), Some(8)],
                },
                Instr::Binary {
                    op: BinaryOp::Mul,
                    res: 9,
                    lhs: 1,
                    rhs: 1
                },
            ]
        );
        assert_eq!(g.body[6], un(UnaryOp::Sin, 10, 9));
        assert_eq!(g.body.len(), 13);
    }

    #[test]
    fn more_than_four_lanes_split_and_dead_lanes_are_dropped() {
        let mut body: Vec<Instr> = (0..6).map(|k| input(k, k)).collect();
        body.extend((0..6).map(|k| un(UnaryOp::Tanh, 10 + k, k)));
        // Only tanh(x0..x4) are used; tanh(x5) is dead.
        body.push(add(20, 10, 11));
        body.push(add(21, 20, 12));
        body.push(add(22, 21, 13));
        body.push(add(23, 22, 14));
        body.push(out(23, 0));
        let mut f = func(body);
        f.inputs[0].size = 6;
        let g = eliminate_dead_code(group_calls(f));
        check_body(&g).unwrap();
        let lanes: Vec<&Instr> = g
            .body
            .iter()
            .filter(|i| matches!(i, Instr::Lanes { .. }))
            .collect();
        assert_eq!(
            lanes,
            vec![
                &Instr::Lanes {
                    func: LaneFn::Tanh,
                    args: vec![0, 1, 2, 3],
                    res: vec![Some(10), Some(11), Some(12), Some(13)],
                },
                &Instr::Lanes {
                    func: LaneFn::Tanh,
                    args: vec![4, 5],
                    res: vec![Some(14), None],
                },
            ]
        );
        // A lanes call with no live result goes away.
        let mut h = g.clone();
        h.body.retain(|i| !matches!(i, Instr::Output { .. }));
        h.body.push(out(0, 0));
        let h = eliminate_dead_code(h);
        assert_eq!(h.body, vec![input(0, 0), out(0, 0)]);
    }

    fn sub(res: usize, lhs: usize, rhs: usize) -> Instr {
        Instr::Binary {
            op: BinaryOp::Sub,
            res,
            lhs,
            rhs,
        }
    }
    fn fma(res: usize, abc: (usize, usize, usize), neg_product: bool, neg_addend: bool) -> Instr {
        Instr::MulAdd {
            res,
            a: abc.0,
            b: abc.1,
            c: abc.2,
            neg_product,
            neg_addend,
        }
    }

    #[test]
    fn single_use_products_fuse_into_their_addition() {
        // m3 = x0 * x1 (one use) fuses into a4 = m3 + x2; q5 = sq(x0) into s6 = x2 - q5
        // (negated product); m7 = x1 * x2 into s8 = m7 - a4 (negated addend); m9 = x0 * x2 has
        // two uses (a10 and the output) and stays; in a11 = m12 + m13... both are products and
        // only the first fuses.
        let mut f = func(vec![
            input(0, 0),
            input(1, 1),
            input(2, 1),
            mul(3, 0, 1),
            add(4, 3, 2),
            un(UnaryOp::Sq, 5, 0),
            sub(6, 2, 5),
            mul(7, 1, 2),
            sub(8, 7, 4),
            mul(9, 0, 2),
            add(10, 9, 8),
            mul(12, 0, 0),
            mul(13, 1, 1),
            add(11, 12, 13),
            add(14, 10, 6),
            add(15, 14, 11),
            add(16, 15, 9),
            out(16, 0),
        ]);
        f.outputs[0].size = 1;
        let g = eliminate_dead_code(fuse_mul_add(f));
        assert_eq!(
            g.body,
            vec![
                input(0, 0),
                input(1, 1),
                input(2, 1),
                fma(4, (0, 1, 2), false, false),
                fma(6, (0, 0, 2), true, false),
                fma(8, (1, 2, 4), false, true),
                mul(9, 0, 2),
                add(10, 9, 8),
                mul(13, 1, 1),
                fma(11, (0, 0, 13), false, false),
                add(14, 10, 6),
                add(15, 14, 11),
                add(16, 15, 9),
                out(16, 0),
            ]
        );
        // `t + t` reads the product twice: two uses, not fused.
        let h = func(vec![input(0, 0), mul(1, 0, 0), add(2, 1, 1), out(2, 0)]);
        assert_eq!(fuse_mul_add(h.clone()), h);
        check_body(&g).unwrap();
    }

    #[test]
    fn run_passes_checks_each_pass() {
        fn broken(mut f: Function) -> Result<Function> {
            f.body.remove(0);
            Ok(f)
        }
        let law = Law {
            format_version: crate::FORMAT_VERSION,
            generator: String::new(),
            casadi_version: String::new(),
            regenerate: String::new(),
            options: vec![],
            layout: vec![],
            functions: vec![func(vec![
                Instr::Input {
                    res: 0,
                    input: 0,
                    nz: 0,
                },
                Instr::Output {
                    arg: 0,
                    output: 0,
                    nz: 0,
                },
            ])],
        };
        assert_eq!(run_passes(law.clone(), DEFAULT_PASSES).unwrap(), law);
        let err = run_passes(law, &[("broken", broken)]).unwrap_err();
        assert!(
            matches!(&err, Error::Internal(m) if m.contains("pass broken")),
            "{err:?}"
        );
    }
}
