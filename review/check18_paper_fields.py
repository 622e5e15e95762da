# ruff: noqa: E501, B007, B023
"""Reviewer's check: critical_values of the paper brake in each field at several speeds vs a
fine eigenvalue grid + brentq on brake_family's matrices (numpy eigvals: a different
algorithm than the Hurwitz polynomial in the field)."""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
import models18 as m18  # noqa: E402

import brakectl  # noqa: E402

p = brakectl.preset("paper")
cases = [("mu", 0.0, 1.0), ("k", 1e5, 2e7), ("d", 0.0, 200.0), ("alpha", 0.2, 3.0),
         ("r", 0.05, 0.3), ("h", 0.0, 0.1), ("d_t", 0.0, 100.0), ("N0", 100.0, 20000.0),
         ("I_D3", 0.01, 1.0)]
worst = 0.0
for name, lo, hi in cases:
    for S in (2.0, 7.0, 30.0, 200.0):
        try:
            base = p.value(name)
        except ValueError as e:
            print(name, "skip", e)
            break
        def asm(v, S=S, name=name):
            return brakectl.brake_family(p.with_value(name, v)).matrices(S)
        try:
            cv = brakectl.critical_values(p, name, (lo, hi), speed=S)
        except Exception as e:  # noqa: BLE001
            print(f"{name} S={S}: {type(e).__name__}: {e}")
            continue
        ref, a0, a1 = m18.crossings_ref(asm, lo, hi, n=1501)
        vals = [c.value for c in cv.crossings]
        ok = len(vals) == len(ref) and cv.unstable_poles == (a0, a1)
        errs = [abs(v - r) / max(abs(r), 1e-12) for v, (r, _) in zip(vals, ref, strict=False)]
        worst = max([worst] + errs)
        print(f"{name:5s} S={S:6g} {cv.method:8s} ends {cv.unstable_poles} ref {(a0, a1)} "
              f"n {len(vals)} ref {len(ref)} maxrel {max(errs, default=0):.1e} {'OK' if ok else 'MISMATCH'}")
        if not ok:
            print("    got", vals, "ref", ref)
print("worst rel", worst)
