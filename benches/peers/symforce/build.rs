//! Build script of the SymForce peer: compiles SymForce's generated C++ of the law
//! (`generated/cpp/*.cc` and `generated/cpp_jacobian/step_jacobian.cc`, templates on Scalar
//! instantiated for double and float) and the C entry
//! points of `cpp/wrap.cc` into `libquadtrack_sf.a`, at cargo's opt-level (`-O3` in `cargo bench`,
//! `-O0` in the test and release builds, which only check its values: the root Cargo.toml) with
//! the target flags that match rustc's (`benches/common/cflags.rs`: `-march=native` in the native
//! build).
//!
//! Eigen: the generated code uses only fixed-size matrices and element access, which the shim in
//! `eigen_shim/` provides, so the crate builds without Eigen installed; set
//! `QUADTRACK_EIGEN_INCLUDE` to a folder holding Eigen (e.g. `/usr/include/eigen3`) to build against
//! the real Eigen instead.
use std::env;
use std::path::PathBuf;

include!("../../common/cflags.rs");

fn main() {
    let here = PathBuf::from(env::var("CARGO_MANIFEST_DIR").expect("CARGO_MANIFEST_DIR"));
    let generated = here.join("generated/cpp");
    let jacobian = here.join("generated/cpp_jacobian");
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-changed=../../common/cflags.rs");
    println!("cargo:rerun-if-changed=cpp/wrap.cc");
    println!("cargo:rerun-if-changed=eigen_shim/Eigen/Core");
    println!("cargo:rerun-if-changed=generated/cpp");
    println!("cargo:rerun-if-changed=generated/cpp_jacobian");
    println!("cargo:rerun-if-changed=../../../generated/include/quadtrack_layout.h");
    println!("cargo:rerun-if-env-changed=QUADTRACK_EIGEN_INCLUDE");
    let eigen = match env::var("QUADTRACK_EIGEN_INCLUDE") {
        Ok(dir) if !dir.is_empty() => {
            let dir = PathBuf::from(dir);
            assert!(
                dir.join("Eigen/Core").is_file(),
                "QUADTRACK_EIGEN_INCLUDE={}: no Eigen/Core there",
                dir.display()
            );
            dir
        }
        _ => here.join("eigen_shim"),
    };
    let mut b = cc::Build::new();
    b.cpp(true)
        .std("c++14")
        .debug(false)
        .warnings(false)
        .include(&generated)
        .include(&jacobian)
        .include(&eigen)
        .include(here.join("../../../generated/include"))
        .file(here.join("cpp/wrap.cc"));
    for name in ["step", "chi", "alpha_omega_dot", "tau"] {
        b.file(generated.join(format!("{name}.cc")));
    }
    b.file(jacobian.join("step_jacobian.cc"));
    let flags = arch_flags();
    for f in &flags {
        b.flag(f);
    }
    b.compile("quadtrack_sf");
    // cc follows cargo's opt-level: 3 in `cargo bench` (the root Cargo.toml), 0 in the test and
    // release builds, which only check the peer's values (the Jacobian form alone takes 35 s of
    // g++ at -O3, 2 s at -O0).
    let opt = env::var("OPT_LEVEL").unwrap_or_else(|_| "?".into());
    println!(
        "cargo:rustc-env=QUADTRACK_SF_CXXFLAGS=-O{opt} {} (Eigen: {})",
        flags.join(" "),
        eigen.display()
    );
}
