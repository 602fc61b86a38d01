"""Generate the SymForce peer's code of the law (law.py) into a folder:

    cpp/*.h, *.cc                  C++ (Eigen), one template on Scalar per function, instantiated
                                   for double and float
    rust_f64/, rust_f32/           SymForce's Rust (nalgebra), f64 and f32, exactly as emitted

The derivation and generation times are printed to stderr (as JSON).

Usage: python generate.py ROOT OUT   (ROOT: the repository, for the layout; OUT: the folder)
"""

from __future__ import annotations

import json
import shutil
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import law  # noqa: E402
from symforce import codegen  # noqa: E402
from symforce.codegen import CppConfig  # noqa: E402
from symforce.codegen.backends.rust.rust_code_printer import ScalarType  # noqa: E402
from symforce.codegen.backends.rust.rust_config import RustConfig  # noqa: E402
from symforce.codegen.codegen_config import ZeroEpsilonBehavior  # noqa: E402
from symforce.values import Values  # noqa: E402

#: The generated functions: name, the outputs (the golden vectors' names, None: all), what they are.
FUNCTIONS = {
    "step": (None, "One evaluation of the whole law (exact variant): every intermediate, f, tau and "
             "the rotor forces (17)-(66)."),
    "chi": (["chi"], "chi of (50): the body rate of alpha_q, from alpha_eta2' along (1)."),
    "alpha_omega_dot": (["alpha_omega_dot"], "alpha_omega' of (59) along (1) (ERRATA 6, exact)."),
    "tau": (["tau"], "The moment tau of (63) with the exact alpha_omega'."),
}


def backends():
    """Backend folder -> config: C++ (one template on Scalar, instantiated for double and float) and
    SymForce's Rust as emitted, f64 and f32."""
    allow = ZeroEpsilonBehavior.ALLOW
    return {
        "cpp": CppConfig(zero_epsilon_behavior=allow, explicit_template_instantiation_types=["double", "float"]),
        "rust_f64": RustConfig(zero_epsilon_behavior=allow, scalar_type=ScalarType.DOUBLE),
        "rust_f32": RustConfig(zero_epsilon_behavior=allow, scalar_type=ScalarType.FLOAT),
    }


def main(root: Path, out: Path) -> None:
    """Derive the law and write every backend's files under `out`; timings go to stderr."""
    t0 = time.perf_counter()
    L = law.Law(law.load_layout(root))
    timing = {"derive_s": round(time.perf_counter() - t0, 2)}
    allout = L.outputs()
    inputs = Values(**L.u.vectors)
    tmp = Path(tempfile.mkdtemp())
    try:
        for backend, config in backends().items():
            for name, (keys, doc) in FUNCTIONS.items():
                outputs = Values(**{k: allout[k] for k in (keys or allout)})
                t = time.perf_counter()
                cg = codegen.Codegen(inputs=inputs, outputs=outputs, config=config, name=name, docstring=doc)
                where = tmp / backend / name
                cg.generate_function(output_dir=where, skip_directory_nesting=True, namespace="quadtrack_sf")
                timing[f"{backend}/{name}_s"] = round(time.perf_counter() - t, 2)
                for f in sorted(where.rglob("*")):
                    if f.is_file() and f.suffix in (".h", ".cc", ".rs"):
                        dest = out / backend / f.name
                        dest.parent.mkdir(parents=True, exist_ok=True)
                        shutil.copyfile(f, dest)
    finally:
        shutil.rmtree(tmp)
    timing["total_s"] = round(time.perf_counter() - t0, 2)
    print(json.dumps(timing), file=sys.stderr)


if __name__ == "__main__":
    main(Path(sys.argv[1]).resolve(), Path(sys.argv[2]).resolve())
