"""Compare a freshly generated tree with the committed one (`--check`), or install it.

Text files must match byte for byte. Golden vectors (`golden/*.json`) are compared numerically,
|a - b| <= 1e-12 max(|b|, 1) per number, since the host's libm may differ in the last bit.

Usage: python -m quadtrack_codegen.tree check NEW OLD | install NEW OLD
"""

from __future__ import annotations

import json
import os
import shutil
import sys

GOLDEN_RTOL = 1e-12


def files(root: str) -> set[str]:
    out = set()
    for d, _, fs in os.walk(root):
        for f in fs:
            out.add(os.path.relpath(os.path.join(d, f), root))
    return out


def _num_diff(a, b, path="") -> str | None:
    if isinstance(a, dict) and isinstance(b, dict):
        if a.keys() != b.keys():
            return f"{path}: keys differ"
        for k in a:
            d = _num_diff(a[k], b[k], f"{path}.{k}")
            if d:
                return d
        return None
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return f"{path}: lengths {len(a)} != {len(b)}"
        for i, (x, y) in enumerate(zip(a, b)):
            d = _num_diff(x, y, f"{path}[{i}]")
            if d:
                return d
        return None
    if isinstance(a, float) or isinstance(b, float):
        if isinstance(a, (int, float)) and isinstance(b, (int, float)) and abs(a - b) <= GOLDEN_RTOL * max(abs(b), 1):
            return None
        return f"{path}: {a!r} != {b!r}"
    return None if a == b else f"{path}: {a!r} != {b!r}"


def differences(new: str, old: str) -> list[str]:
    fn, fo = files(new), files(old) if os.path.isdir(old) else set()
    out = [f"missing in generated/: {f}" for f in sorted(fn - fo)]
    out += [f"not produced by the model any more: {f}" for f in sorted(fo - fn)]
    for f in sorted(fn & fo):
        with open(os.path.join(new, f), "rb") as a, open(os.path.join(old, f), "rb") as b:
            da, db = a.read(), b.read()
        if da == db:
            continue
        if f.startswith("golden" + os.sep) and f.endswith(".json"):
            d = _num_diff(json.loads(da), json.loads(db))
            if d:
                out.append(f"{f}: {d}")
        else:
            out.append(f"differs: {f}")
    return out


def install(new: str, old: str) -> int:
    """Make `old` equal to `new`: copy changed files (write then rename), delete files no longer made."""
    fn, fo = files(new), files(old) if os.path.isdir(old) else set()
    changed = 0
    for f in sorted(fn):
        src, dst = os.path.join(new, f), os.path.join(old, f)
        if f in fo:
            with open(src, "rb") as a, open(dst, "rb") as b:
                if a.read() == b.read():
                    continue
        os.makedirs(os.path.dirname(dst), exist_ok=True)
        shutil.copyfile(src, dst + ".tmp")
        os.replace(dst + ".tmp", dst)
        changed += 1
    for f in sorted(fo - fn):
        os.unlink(os.path.join(old, f))
        changed += 1
    return changed


def main(argv) -> int:
    if len(argv) != 3 or argv[0] not in ("check", "install"):
        print(__doc__, file=sys.stderr)
        return 2
    cmd, new, old = argv
    if cmd == "check":
        diffs = differences(new, old)
        for d in diffs[:50]:
            print(f"  {d}", file=sys.stderr)
        return 1 if diffs else 0
    n = install(new, old)
    print(f"{n} file(s) updated in {old}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
