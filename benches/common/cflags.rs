// The C compiler's target flags that match rustc's target, for the C and C++ baselines that the
// benchmarks link (included by the root package's build.rs and benches/peers/symforce/build.rs).
//
// `cc` does not pass Rust's target CPU to the C compiler, so a comparison would pit
// `-C target-cpu=native` Rust against baseline-x86-64 C. `arch_flags` therefore turns
// `-C target-cpu=CPU` found in `CARGO_ENCODED_RUSTFLAGS` into `-march=CPU` (`native` stays
// `native`), and otherwise maps the target features Rust enables (`CARGO_CFG_TARGET_FEATURE`,
// e.g. from `-C target-feature=+avx2,+fma`) to their `-m` flags. Without either, gcc builds for
// its default target, like rustc.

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
