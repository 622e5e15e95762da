#!/bin/sh
# Reproduce every defect of review/REPORT18.md (run from the worktree root after `make install`).
# Models: .venv/bin/python review/models18.py /tmp/review18_models
set -u
B=${B:-.venv/bin/brakectl}
D=${D:-/tmp/review18_models}
.venv/bin/python review/models18.py "$D" >/dev/null
cat > "$D/sq.toml" <<'T'
name = "sq"
[parameters]
friction = 0.3
[matrices]
M = "fe4_M.npy"
C0 = "fe4_C.npy"
K0 = ["fe4_K.npy", { file = "fe4_KF.npy", times = ["friction", "friction"] }]
T
cat > "$D/sq2.toml" <<'T'
name = "sq2"
[parameters]
friction = 0.3
[matrices]
M = "hoff.npz:M"
C0 = "hoff.npz:C"
K0 = ["hoff.npz:K", { file = "hoff.npz:KF", times = ["friction", "friction"] }]
T
.venv/bin/python -c "
import numpy as np
np.savez('$D/rig.npz', M=np.eye(3), C=0.1*np.eye(3), K=np.diag([0.,4,9.]), KF=np.array([[0,1.,0],[0,0,0],[0,0,0]]))"
cat > "$D/rig.toml" <<'T'
[parameters]
friction = 0.3
[matrices]
M = "rig.npz:M"
C0 = "rig.npz:C"
K0 = ["rig.npz:K", { file = "rig.npz:KF", times = "friction" }]
T
run() { echo "\$ brakectl $*"; $B "$@"; echo "[exit $?]"; echo; }
echo "## D1 2-DOF complex model, factor sweep"
run critical-value --model "$D/hyst2.toml" --vary friction=0:2
.venv/bin/python review/check18_complex2dof.py
echo "## D2 factor named twice, 4 DOF"
run critical-value --model "$D/sq.toml" --vary friction=0:2
run critical-value --model "$D/sq2.toml" --vary friction=0:2
echo "## D3 --vary speed on a speed-independent model"
run critical-value --model "$D/fe4.toml" --vary speed=1:100
run critical-speed --model "$D/fe4.toml" --range 1:100
echo "## D4 complex crossings: no 'one pole', no half-plane"
run critical-value --model "$D/hyst.toml" --vary friction=0:2
echo "## D5 rigid-body mode in critical-value: 'an undamped mode?'"
run critical-value --model "$D/rig.toml" --vary friction=0.1:2
run critical-speed --model "$D/rig.toml"
echo "## D6 overflow warning lines"
run critical-value --model "$D/fe4.toml" --vary friction=-1e308:1e308
echo "## D7 alpha in deg printed in rad; poles needs --speed for a speed-independent model"
run critical-value --vary alpha=10deg:170deg --speed 5 --set mu=0.4
run poles --model "$D/fe4.toml"
