# ruff: noqa: E501, B007, B023
"""Reviewer's check: a 2-DOF model with complex (hysteretic) stiffness swept in a named
factor. The 2-DOF Hurwitz path is chosen (sweep._two_dof_quadratic ignores is_complex) and
fit_powers casts the matrices to float, discarding the imaginary parts."""
import sys
import warnings
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
import models18 as m18  # noqa: E402

import brakectl  # noqa: E402

Mh, Ch, Kh, KFh = m18.hoffmann(c=20.0)
for eta in (1e-2, 1e-4, 1e-6, 1e-8):
    fam = brakectl.SpeedFamily.from_terms({"M": Mh, "C0": Ch, "K0": Kh * (1 + 1j * eta)},
                                          {"friction": {"K0": KFh}}, {"friction": 0.3})
    ref, a0, a1 = m18.crossings_ref(lambda f: (Mh, Ch, Kh * (1 + 1j * eta) + f * KFh), 0, 2)
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        try:
            cv = brakectl.critical_values(fam, "friction", (0.0, 2.0))
            got = f"{cv.method}: {[(c.value, c.direction) for c in cv.crossings]} ends {cv.unstable_poles}"
        except Exception as e:  # noqa: BLE001
            got = f"{type(e).__name__}: {e}"
    print(f"eta={eta:g}: {got}\n   warnings: {[str(x.message)[:60] for x in w]}\n   ref (numpy grid+brentq): {ref} ends {(a0, a1)}")
