//! Build script of the root package (`quadtrack-suite`): compiles CasADi's own C code of the law,
//! `generated/casadi_c/step_exact.c`, the baseline of `benches/quadtrack.rs`, twice:
//!
//! * `libcasadi_step_exact.a` (in `OUT_DIR`, on the link search path) at `-O3` (symbols `step_exact`, `step_exact_work`, ...);
//! * `libcasadi_step_exact_fastmath.a` at `-O3 -ffast-math`, from a copy of the file in `OUT_DIR`
//!   with every `step_exact` renamed `step_exact_fastmath` (so both link into one binary; a
//!   `-Dstep_exact=...` would miss the `step_exact_*` helpers and the internal
//!   `CASADI_PREFIX(...)` symbols, which are built by token pasting).
//!
//! Both are built with the target flags that match rustc's (`benches/common/cflags.rs`).
use std::env;
use std::fs;
use std::path::PathBuf;

const C_SOURCE: &str = "generated/casadi_c/step_exact.c";

include!("benches/common/cflags.rs");

fn build(name: &str, source: &PathBuf, fast_math: bool, flags: &[String]) {
    let mut b = cc::Build::new();
    // No link directives from cc: they would attach the libraries to the root package's lib,
    // which the bench does not link; `benches/quadtrack.rs` names them in `#[link]` itself.
    b.file(source)
        .opt_level(3)
        .warnings(false)
        .debug(false)
        .cargo_metadata(false);
    for f in flags {
        b.flag(f);
    }
    if fast_math {
        b.flag("-ffast-math");
    }
    b.compile(name);
}

fn main() {
    println!("cargo:rerun-if-changed={C_SOURCE}");
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-changed=benches/common/cflags.rs");
    let flags = arch_flags();
    let out = PathBuf::from(env::var("OUT_DIR").expect("OUT_DIR"));
    let text = fs::read_to_string(C_SOURCE).expect("generated/casadi_c/step_exact.c");
    let renamed = out.join("step_exact_fastmath.c");
    fs::write(&renamed, text.replace("step_exact", "step_exact_fastmath"))
        .expect("write the renamed copy");
    build("casadi_step_exact", &PathBuf::from(C_SOURCE), false, &flags);
    build("casadi_step_exact_fastmath", &renamed, true, &flags);
    println!("cargo:rustc-link-search=native={}", out.display());
    // For BENCHMARKS.md: what the C was built with.
    println!(
        "cargo:rustc-env=QUADTRACK_CASADI_CFLAGS=-O3 {}",
        flags.join(" ")
    );
}
