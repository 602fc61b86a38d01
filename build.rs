//! Build script of the root package (`quadtrack-suite`): compiles CasADi's own C code of the law,
//! `generated/casadi_c/step_exact.c`, the baseline of `benches/quadtrack.rs`, twice:
//!
//! * `libcasadi_step_exact.a` (in `OUT_DIR`, on the link search path) at `-O3` (symbols `step_exact`, `step_exact_work`, ...);
//! * `libcasadi_step_exact_fastmath.a` at `-O3 -ffast-math`, from a copy of the file in `OUT_DIR`
//!   with every `step_exact` renamed `step_exact_fastmath` (so both link into one binary; a
//!   `-Dstep_exact=...` would miss the `step_exact_*` helpers and the internal
//!   `CASADI_PREFIX(...)` symbols, which are built by token pasting).
//!
//! `cc` does not pass Rust's target CPU to the C compiler, so the comparison would pit
//! `-C target-cpu=native` Rust against baseline-x86-64 C. This script therefore turns
//! `-C target-cpu=CPU` found in `CARGO_ENCODED_RUSTFLAGS` into `-march=CPU` (`native` stays
//! `native`), and otherwise maps the target features Rust enables (`CARGO_CFG_TARGET_FEATURE`,
//! e.g. from `-C target-feature=+avx2,+fma`) to their `-m` flags. Without either, gcc builds for
//! its default target, like rustc.
use std::env;
use std::fs;
use std::path::PathBuf;

const C_SOURCE: &str = "generated/casadi_c/step_exact.c";

/// `-C target-cpu=...` from the encoded rustflags (`-C` and its value may be one or two args).
fn target_cpu(encoded: &str) -> Option<String> {
    let args: Vec<&str> = encoded.split('\x1f').filter(|a| !a.is_empty()).collect();
    let mut cpu = None;
    for (i, a) in args.iter().enumerate() {
        let value = if let Some(v) = a.strip_prefix("-Ctarget-cpu=") {
            Some(v)
        } else if *a == "-C" || *a == "--codegen" {
            args.get(i + 1).and_then(|n| n.strip_prefix("target-cpu="))
        } else {
            a.strip_prefix("--codegen=target-cpu=")
        };
        if let Some(v) = value {
            cpu = Some(v.to_string()); // the last one wins, as in rustc
        }
    }
    cpu
}

/// gcc `-m` flags for the x86 target features Rust enabled beyond the baseline.
fn feature_flags(features: &str) -> Vec<String> {
    const MAP: &[(&str, &str)] = &[
        ("sse3", "-msse3"),
        ("ssse3", "-mssse3"),
        ("sse4.1", "-msse4.1"),
        ("sse4.2", "-msse4.2"),
        ("popcnt", "-mpopcnt"),
        ("avx", "-mavx"),
        ("avx2", "-mavx2"),
        ("fma", "-mfma"),
        ("bmi1", "-mbmi"),
        ("bmi2", "-mbmi2"),
        ("lzcnt", "-mlzcnt"),
        ("f16c", "-mf16c"),
        ("avx512f", "-mavx512f"),
        ("avx512dq", "-mavx512dq"),
        ("avx512bw", "-mavx512bw"),
        ("avx512vl", "-mavx512vl"),
        ("avx512cd", "-mavx512cd"),
    ];
    let on: Vec<&str> = features.split(',').collect();
    MAP.iter()
        .filter(|(f, _)| on.contains(f))
        .map(|(_, flag)| (*flag).to_string())
        .collect()
}

fn arch_flags() -> Vec<String> {
    let arch = env::var("CARGO_CFG_TARGET_ARCH").unwrap_or_default();
    let encoded = env::var("CARGO_ENCODED_RUSTFLAGS").unwrap_or_default();
    if let Some(cpu) = target_cpu(&encoded) {
        // gcc spells the aarch64 option -mcpu; x86 takes -march (both know `native`).
        return if arch == "aarch64" {
            vec![format!("-mcpu={cpu}")]
        } else {
            vec![format!("-march={cpu}")]
        };
    }
    if arch == "x86_64" || arch == "x86" {
        feature_flags(&env::var("CARGO_CFG_TARGET_FEATURE").unwrap_or_default())
    } else {
        Vec::new()
    }
}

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
