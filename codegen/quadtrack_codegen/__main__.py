"""Command line of the build step: `python -m quadtrack_codegen --out DIR [--sigma tanh|algebraic]`.

Writes, under DIR: export/law.json (the law, format codegen/EXPORT_FORMAT.md), golden/golden.json
(CasADi's evaluation of every function at seeded points) and casadi_c/step_*.c (CasADi's own C code
of `step`). `codegen/regen` runs this, then the Rust emitter, then compares or installs the result.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

from . import export, golden
from .functions import specs
from .model import DEFAULT_SIGMA, SIGMAS, Law


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m quadtrack_codegen", description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", required=True, help="output folder (a generated/ tree)")
    ap.add_argument("--sigma", default=DEFAULT_SIGMA, choices=sorted(SIGMAS),
                    help="saturation function of Definition 3.1 (default: %(default)s)")
    ap.add_argument("--points", type=int, default=golden.N_POINTS, help="number of golden points")
    ap.add_argument("--table", action="store_true", help="print the table of exported functions and exit")
    a = ap.parse_args(argv)

    t0 = time.perf_counter()
    law = Law(sigma=a.sigma)
    sp = specs(law)
    if a.table:
        print("| module | function | inputs -> outputs | equations |")
        print("|---|---|---|---|")
        for s in sp:
            print(f"| {s.module} | `{s.name}` | `{s.signature()}` | {' '.join(s.equations)} |")
        return 0
    doc, fns = export.export_document(sp, {"sigma": a.sigma})
    export.write_atomic(os.path.join(a.out, "export", "law.json"), export.dumps(doc))
    export.write_casadi_c(sp, os.path.join(a.out, "casadi_c"))
    gold = golden.golden_document(sp, fns, a.points)
    export.write_atomic(os.path.join(a.out, "golden", "golden.json"), export.dumps(gold))
    n = sum(f["n_instructions"] for f in doc["functions"])
    print(f"quadtrack-codegen: {len(doc['functions'])} functions, {n} instructions, "
          f"{len(gold['points'])} golden points, sigma={a.sigma}, {time.perf_counter() - t0:.2f} s",
          file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
