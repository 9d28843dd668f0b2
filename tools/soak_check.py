#!/usr/bin/python3
"""Checks of tools/soak.sh.

  soak_check.py readable FILE...   every FILE opens with h5py and every dataset in it reads
                                   (virtual datasets: their segments too); exit 1 naming the first
                                   that does not
  soak_check.py same A.h5 B.h5     every dataset of A is in B with the same shape, dtype and bits,
                                   and the reverse (wall-clock observables and /provenance left
                                   out); exit 1 naming the differences
"""
import sys

import h5py
import numpy as np

SKIP = ("solve_seconds", "wall_time", "provenance")


def datasets(f):
    out = {}

    def visit(name, obj):
        if isinstance(obj, h5py.Dataset) and not any(s in name for s in SKIP):
            out[name] = obj[()]

    f.visititems(visit)
    return out


def readable(paths):
    for p in paths:
        try:
            with h5py.File(p, "r") as f:
                datasets(f)
        except Exception as e:  # noqa: BLE001 -- any failure to read is the finding
            print(f"{p}: unreadable: {e}")
            return 1
    return 0


def same(a, b):
    with h5py.File(a, "r") as fa, h5py.File(b, "r") as fb:
        da, db = datasets(fa), datasets(fb)
        status_a = fa["observables"].attrs.get("status")
        status_b = fb["observables"].attrs.get("status")
    bad = sorted(set(da) ^ set(db))
    for k in sorted(set(da) & set(db)):
        x, y = np.asarray(da[k]), np.asarray(db[k])
        if x.shape != y.shape or x.dtype != y.dtype or x.tobytes() != y.tobytes():
            bad.append(k)
    if status_a != status_b:
        bad.append(f"status {status_a!r} vs {status_b!r}")
    if bad:
        print(f"{a} vs {b}: {len(bad)} differences: {', '.join(bad[:8])}")
        return 1
    return 0


def main(argv):
    if len(argv) >= 2 and argv[0] == "readable":
        return readable(argv[1:])
    if len(argv) == 3 and argv[0] == "same":
        return same(argv[1], argv[2])
    print(__doc__, file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
