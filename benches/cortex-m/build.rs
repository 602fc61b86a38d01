//! Build script of the bare-metal harness:
//!
//! * `golden.rs` (in `OUT_DIR`): the inputs of every golden point of
//!   `generated/golden/golden.json` as static arrays in the harness's precision (feature `f32` or
//!   `f64`), rounded here, so the binary does no conversion at run time;
//! * CasADi's C of the law (`generated/casadi_c/step_exact.c`) and its wrapper, built with
//!   arm-none-eabi-gcc at `-O3 -fno-math-errno` for the same core as the Rust (`-C target-cpu`:
//!   `cortex-m4` with `fpv4-sp-d16`, or `cortex-m7` with `fpv5-d16`). For f32, `casadi_real` is
//!   `float`, constants are single (`-fsingle-precision-constant`) and the math calls are newlib's
//!   float functions (`tanhf`, `sinf`, ...: `casadi_f32.h`, forced in with `-include`);
//! * SymForce's generated C++ of the law (`benches/peers/symforce/generated/cpp/step.cc`, the template
//!   `quadtrack_sf::Step<Scalar>`) and its wrapper (`src/symforce_wrapper.cc`), built with
//!   arm-none-eabi-g++ at `-O3 -fno-math-errno -fno-exceptions -fno-rtti` for the same core, against
//!   Debian's Eigen 3.4 (`/usr/include/eigen3`, libeigen3-dev; `QUADTRACK_EIGEN_INCLUDE` names
//!   another folder) with `EIGEN_NO_DEBUG` and `EIGEN_MAX_STATIC_ALIGN_BYTES=0` (no SIMD to align
//!   for, so the harness's arrays pass as Eigen vectors without a copy). The scalar is `float` for
//!   f32, `double` for f64; no `-fsingle-precision-constant`: SymForce writes every constant as
//!   `Scalar(...)` or an integer, so `Step<float>` has no double constant to demote, and the flag would
//!   change the meaning of any double expression in Eigen or libstdc++'s headers instead. The
//!   `std::tanh`, `std::pow`, ... of `<cmath>` call newlib's `tanhf`, `powf`, ... (or the double
//!   functions); no libstdc++ or libsupc++ is linked (nothing references them);
//! * newlib's `libm.a` and `libc.a` for that core's multilib, on the link line (CasADi's C and
//!   SymForce's C++ call `tanh`, `sin`, ...; the Rust needs none of it).
use std::env;
use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

const GOLDEN: &str = "../../generated/golden/golden.json";
const CASADI_C: &str = "../../generated/casadi_c/step_exact.c";
const WRAPPER_C: &str = "src/casadi_wrapper.c";
const SYMFORCE_CPP: &str = "../peers/symforce/generated/cpp";
const SYMFORCE_WRAPPER: &str = "src/symforce_wrapper.cc";
const LAYOUT_H: &str = "../../generated/include";
/// The golden inputs (by the layout's input names) and the static each becomes. Their sizes come
/// from the data; the harness's `[S; layout::*::SIZE]` parameters check them at compile time.
const INPUTS: [(&str, &str); 4] = [("x", "X"), ("r", "R"), ("p", "P"), ("F_d_hat", "FD")];

fn golden(out: &Path, f32: bool) {
    let text = fs::read_to_string(GOLDEN).expect("generated/golden/golden.json");
    let g: serde_json::Value = serde_json::from_str(&text).expect("golden.json parses");
    let points = g["points"].as_array().expect("points");
    let ty = if f32 { "f32" } else { "f64" };
    let mut s = String::new();
    writeln!(s, "pub const N_POINTS: usize = {};", points.len()).unwrap();
    for (key, name) in INPUTS {
        let size = points[0]["inputs"][key]
            .as_array()
            .expect("input array")
            .len();
        writeln!(
            s,
            "pub static {name}: [[{ty}; {size}]; {}] = [",
            points.len()
        )
        .unwrap();
        for p in points {
            let v = p["inputs"][key].as_array().expect("input array");
            assert_eq!(v.len(), size, "golden input {key} has {} entries", v.len());
            s.push_str("    [");
            for x in v {
                let x = x.as_f64().expect("number");
                // `{:?}` prints the shortest text that reads back to the same value.
                if f32 {
                    write!(s, "{:?}_f32, ", x as f32).unwrap();
                } else {
                    write!(s, "{x:?}_f64, ").unwrap();
                }
            }
            s.push_str("],\n");
        }
        s.push_str("];\n");
    }
    fs::write(out.join("golden.rs"), s).expect("write golden.rs");
}

/// SymForce's step and its wrapper, with arm-none-eabi-g++ for the core of `core_flags` (the
/// `-mcpu`, `-mfpu`, `-mfloat-abi`, `-mthumb` of the C) against Eigen.
fn symforce(core_flags: &[String], f32: bool) {
    let eigen = env::var("QUADTRACK_EIGEN_INCLUDE")
        .ok()
        .filter(|d| !d.is_empty())
        .unwrap_or_else(|| "/usr/include/eigen3".into());
    assert!(
        Path::new(&eigen).join("Eigen/Core").is_file(),
        "Eigen not found at {eigen} (install libeigen3-dev, or set QUADTRACK_EIGEN_INCLUDE)"
    );
    let mut b = cc::Build::new();
    b.cpp(true)
        .cpp_link_stdlib(None)
        .compiler("arm-none-eabi-g++")
        .archiver("arm-none-eabi-ar")
        .std("c++14")
        .include(SYMFORCE_CPP)
        .include(&eigen)
        .include(LAYOUT_H)
        .file(format!("{SYMFORCE_CPP}/step.cc"))
        .file(SYMFORCE_WRAPPER)
        .opt_level(3)
        .debug(true)
        .warnings(false)
        .flag("-fno-math-errno")
        .flag("-fno-exceptions")
        .flag("-fno-rtti")
        .define("EIGEN_NO_DEBUG", None)
        .define("EIGEN_MAX_STATIC_ALIGN_BYTES", "0")
        .define("QT_SYMFORCE_SCALAR", if f32 { "float" } else { "double" });
    for f in core_flags {
        b.flag(f);
    }
    b.compile("symforce_step");
}

fn main() {
    for f in [
        GOLDEN,
        CASADI_C,
        WRAPPER_C,
        SYMFORCE_CPP,
        SYMFORCE_WRAPPER,
        LAYOUT_H,
        "memory.x",
        "build.rs",
    ] {
        println!("cargo:rerun-if-changed={f}");
    }
    println!("cargo:rerun-if-env-changed=QUADTRACK_EIGEN_INCLUDE");
    let out = PathBuf::from(env::var("OUT_DIR").expect("OUT_DIR"));
    let f32 = env::var_os("CARGO_FEATURE_F32").is_some();
    assert!(
        f32 != env::var_os("CARGO_FEATURE_F64").is_some(),
        "build with exactly one of the features f32, f64"
    );
    golden(&out, f32);
    fs::copy("memory.x", out.join("memory.x")).expect("memory.x");
    println!("cargo:rustc-link-search={}", out.display());

    // The core the Rust is built for (`-C target-cpu=...`), else cortex-m4 for f32, cortex-m7 for f64.
    let encoded = env::var("CARGO_ENCODED_RUSTFLAGS").unwrap_or_default();
    let cpu = encoded
        .split('\x1f')
        .filter_map(|a| {
            a.strip_prefix("target-cpu=")
                .or_else(|| a.strip_prefix("-Ctarget-cpu="))
        })
        .next_back()
        .map(str::to_string)
        .unwrap_or_else(|| {
            if f32 {
                "cortex-m4".into()
            } else {
                "cortex-m7".into()
            }
        });
    let fpu = if cpu == "cortex-m7" {
        "fpv5-d16"
    } else {
        "fpv4-sp-d16"
    };
    let mut flags = vec![
        format!("-mcpu={cpu}"),
        format!("-mfpu={fpu}"),
        "-mfloat-abi=hard".into(),
        "-mthumb".into(),
    ];
    let mut b = cc::Build::new();
    b.compiler("arm-none-eabi-gcc")
        .archiver("arm-none-eabi-ar")
        .file(CASADI_C)
        .file(WRAPPER_C)
        .opt_level(3)
        .debug(true)
        .warnings(false)
        .flag("-fno-math-errno");
    if f32 {
        let header = out.join("casadi_f32.h");
        fs::write(
            &header,
            "/* CasADi's C in single precision: newlib's float functions. */\n#include <math.h>\n\
             #define tanh tanhf\n#define sin sinf\n#define cos cosf\n#define asin asinf\n\
             #define atan atanf\n#define sqrt sqrtf\n#define fabs fabsf\n",
        )
        .expect("write casadi_f32.h");
        b.define("casadi_real", "float");
        flags.push("-fsingle-precision-constant".into());
        flags.push("-include".into());
        flags.push(header.display().to_string());
    }
    for f in &flags {
        b.flag(f);
    }
    b.compile("casadi_step");
    symforce(&flags[..4], f32);
    // newlib for the same multilib as the C.
    let mut gcc = Command::new("arm-none-eabi-gcc");
    gcc.args(&flags[..4]).arg("-print-file-name=libm.a");
    let libm =
        String::from_utf8(gcc.output().expect("arm-none-eabi-gcc runs").stdout).expect("utf-8");
    let dir = Path::new(libm.trim())
        .parent()
        .expect("libm.a has a folder")
        .to_path_buf();
    assert!(
        dir.join("libm.a").exists(),
        "newlib's libm.a not found (install libnewlib-arm-none-eabi)"
    );
    println!("cargo:rustc-link-search=native={}", dir.display());
    println!("cargo:rustc-link-lib=static=m");
    println!("cargo:rustc-link-lib=static=c");
}
