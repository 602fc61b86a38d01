"""Generate the SymForce peer's code of the law (law.py) into a folder:

    cpp/*.h, *.cc                  C++ (Eigen), one template on Scalar per function, instantiated
                                   for double and float
    cpp_jacobian/step_jacobian.*   the C++ step with the derivatives as Jacobian times w'
    rust_f64/, rust_f32/           SymForce's Rust (nalgebra), f64 and f32, exactly as emitted
    rust_patched_f64/, rust_patched_f32/
                                   the same from PatchedRustPrinter (the base of every power and
                                   every sum in parentheses)

The derivation and generation times are printed to stderr (as JSON).

Usage: python generate.py ROOT OUT   (ROOT: the repository, for the layout; OUT: the folder)
"""

from __future__ import annotations

import json
import shutil
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import law  # noqa: E402
from symforce import codegen  # noqa: E402
from symforce.codegen import CppConfig  # noqa: E402
from symforce.codegen.backends.rust.rust_code_printer import RustCodePrinter, ScalarType  # noqa: E402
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


class PatchedRustPrinter(RustCodePrinter):
    """SymForce 0.12.0's Rust printer with two fixes, both parentheses it drops (wrong code that
    compiles; docs/VERIFICATION.md, "SymForce's Rust printer"):

    * the base of a power: the stock printer writes `(x0 + x1)**3` as `x0 + x1.powf(3)`;
    * a sum in a product with a rational coefficient: `-(x0 + x1)/2` as `-(1/2)*x0 + x1`.

    This prints the base of every power and every sum in parentheses.
    """

    def _print_Pow(self, expr, rational=None):
        base = f"({self._print(expr.base)})"
        if expr.exp.is_rational:
            return f"{base}.powf({self._print_Rational(expr.exp)})"
        return f"{base}.powf({self._print(expr.exp)})"

    def _print_Add(self, expr, order=None):
        return f"({super()._print_Add(expr, order)})"


@dataclass
class PatchedRustConfig(RustConfig):
    """RustConfig with PatchedRustPrinter."""

    def printer(self):
        return PatchedRustPrinter(scalar_type=self.scalar_type)


def backends():
    """Backend folder -> (config, derivative, functions): C++ (one template on Scalar, instantiated
    for double and float), SymForce's Rust as emitted and from the patched printer, f64 and f32,
    with the derivatives along
    the flow as d/ds e(w + s w') (law.Law.d_dt); and the C++ step with them as Jacobian times w'
    (`step_jacobian`), to show what that form costs."""
    allow = ZeroEpsilonBehavior.ALLOW
    every = list(FUNCTIONS)
    cpp = CppConfig(zero_epsilon_behavior=allow, explicit_template_instantiation_types=["double", "float"])
    return {
        "cpp": (cpp, "flow", every),
        "cpp_jacobian": (cpp, "jacobian", ["step"]),
        "rust_f64": (RustConfig(zero_epsilon_behavior=allow, scalar_type=ScalarType.DOUBLE), "flow", every),
        "rust_f32": (RustConfig(zero_epsilon_behavior=allow, scalar_type=ScalarType.FLOAT), "flow", every),
        "rust_patched_f64": (PatchedRustConfig(zero_epsilon_behavior=allow, scalar_type=ScalarType.DOUBLE),
                             "flow", every),
        "rust_patched_f32": (PatchedRustConfig(zero_epsilon_behavior=allow, scalar_type=ScalarType.FLOAT),
                             "flow", every),
    }


def main(root: Path, out: Path) -> None:
    """Derive the law and write every backend's files under `out`; timings go to stderr."""
    timing = {}
    laws = {}
    t0 = time.perf_counter()
    for derivative in ("flow", "jacobian"):
        t = time.perf_counter()
        laws[derivative] = law.Law(law.load_layout(root), derivative=derivative)
        timing[f"derive_{derivative}_s"] = round(time.perf_counter() - t, 2)
    tmp = Path(tempfile.mkdtemp())
    try:
        for backend, (config, derivative, names) in backends().items():
            L = laws[derivative]
            allout = L.outputs()
            inputs = Values(**L.u.vectors)
            for name in names:
                keys, doc = FUNCTIONS[name]
                if derivative != "flow":
                    name, doc = f"{name}_{derivative}", f"{doc} Derivatives along the flow as Jacobian times w'."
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
