//! Sets cfg `f64_simd` where `wide`'s `f64x4` is SIMD (x86 with SSE2, AArch64 with NEON, wasm32
//! with simd128); elsewhere (32-bit ARM such as the Cortex-M7, RISC-V, ...) it is plain arrays,
//! and f64's four-lane functions are evaluated lane by lane instead (src/lib.rs, `lanes_scalar`).
use std::env;

fn main() {
    println!("cargo::rerun-if-changed=build.rs");
    println!("cargo::rustc-check-cfg=cfg(f64_simd)");
    let arch = env::var("CARGO_CFG_TARGET_ARCH").unwrap_or_default();
    let features = env::var("CARGO_CFG_TARGET_FEATURE").unwrap_or_default();
    let has = |f: &str| features.split(',').any(|x| x == f);
    let simd = match arch.as_str() {
        "x86" | "x86_64" => has("sse2"),
        "aarch64" => has("neon"),
        "wasm32" => has("simd128"),
        _ => false,
    };
    if simd {
        println!("cargo::rustc-cfg=f64_simd");
    }
}
