# ruff: noqa: E501, B007, B023
"""Reviewer's check of critical_values on the reviewer's own models against independent
references (numpy eigenvalues of matrices assembled here, a 4001-point grid + brentq; closed
forms). Run: .venv/bin/python review/check18_values.py [folder]"""

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
import models18 as m18  # noqa: E402

import brakectl  # noqa: E402

folder = Path(sys.argv[1] if len(sys.argv) > 1 else "/tmp/review18_models")
m18.write(folder)


def report(tag, got, ref):
    rel = abs(got - ref) / max(abs(ref), 1e-300)
    print(f"{tag:50s} got {got!r:24} ref {ref!r:24} rel {rel:.2g}")
    return rel


M, C, K, KF = m18.fe4()
ref, n0, n1 = m18.crossings_ref(lambda f: (M, C, K + f * KF), 0.0, 2.0)
cv = brakectl.critical_values(brakectl.load_model(folder / "fe4.toml"), "friction", (0, 2))
print("fe4", cv.summary, cv.unstable_poles, "ref ends", n0, n1, "ref", ref)
for c, (r, d) in zip(cv.crossings, ref, strict=False):
    report("fe4 crossing", c.value, r)

prod = brakectl.load_model(folder / "prod.toml").with_value("pressure", 2.0)
cvp = brakectl.critical_values(prod, "friction", (0, 2))
refp, *_ = m18.crossings_ref(lambda f: (M, C, K + 2.0 * f * KF), 0.0, 2.0)
for c, (r, d) in zip(cvp.crossings, refp, strict=False):
    report("prod (pressure=2) crossing", c.value, r)
cvq = brakectl.critical_values(brakectl.load_model(folder / "prod.toml"), "pressure", (0.1, 5))
refq, *_ = m18.crossings_ref(lambda p: (M, C, K + 0.3 * p * KF), 0.1, 5.0)
for c, (r, d) in zip(cvq.crossings, refq, strict=False):
    report("prod pressure crossing (friction=0.3)", c.value, r)

# hysteretic
Kh = K * (1 + 0.02j)
refh, h0, h1 = m18.crossings_ref(lambda f: (M, C, Kh + f * KF), 0.0, 2.0)
cvh = brakectl.critical_values(brakectl.load_model(folder / "hyst.toml"), "friction", (0, 2))
print("hyst", cvh.summary, cvh.unstable_poles, "ref ends", h0, h1, [(round(r, 12), d) for r, d in refh])
for c, (r, d) in zip(cvh.crossings, refh, strict=False):
    report("hyst crossing", c.value, r)

# Hoffmann-type, closed form derived in models18 (damped: b^2 = c^2 a)
k1, k2, k3, kn, c = 1e4, 2e4, 5e3, 1e4, 20.0
mu_c = ((k1 - k2) ** 2 / 4 + k3 ** 2 + c * c * (k1 + k2 + 2 * k3) / 2) / (kn * k3)
cvo = brakectl.critical_values(brakectl.load_model(folder / "hoff.toml"), "friction", (0, 2))
report("hoff critical friction (closed form)", cvo.critical_value, mu_c)
print("  method", cvo.method)

# rotor, closed form
for tag, n3 in (("rotor", True), ("rotor2", False)):
    _, _, _, _, Om, wn = m18.rotor(n3)
    cs = brakectl.critical_speeds(brakectl.load_model(folder / f"{tag}.toml"), (1.0, 2000.0))
    report(f"{tag} threshold speed (closed form wn(1+ce/ci))", cs.crossings[0].speed, Om)
    report(f"{tag} frequency (closed form wn/2pi)", cs.crossings[0].frequency_hz, wn / 2 / np.pi)
    print("  ", cs.summary, cs.method)
    cvs = brakectl.critical_values(brakectl.load_model(folder / f"{tag}.toml"), "speed", (1.0, 2000.0))
    print("  critical_values speed:", cvs.summary, cvs.critical_value)

# paper brake: critical mu at speed 10, numpy grid on brake_family matrices
p = brakectl.preset("paper")
for S in (3.0, 7.0, 10.0, 50.0):
    cvm = brakectl.critical_values(p, "mu", (0.0, 1.0), speed=S)
    def asm(mu, S=S):
        return brakectl.brake_family(p.with_value("mu", mu)).matrices(S)
    refm, a0, a1 = m18.crossings_ref(asm, 0.0, 1.0, n=2001)
    print(f"paper S={S}", cvm.summary, cvm.unstable_poles, (a0, a1), [(r, d) for r, d in refm])
    for c, (r, d) in zip(cvm.crossings, refm, strict=False):
        report(f"paper mu crossing S={S}", c.value, r)
