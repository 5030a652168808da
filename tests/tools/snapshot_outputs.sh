#!/usr/bin/env bash
# Writes the outputs of a fixed set of `shimmy` commands and FMU runs (FMPy) to DIR, so
# that a refactor can be shown bit-identical: run it before and after, then `diff -r`.
#
# usage: bash tests/tools/snapshot_outputs.sh DIR [FMU]
# Uses target/release/shimmy and .venv (as tests/run_all.sh makes it).
set -euo pipefail
cd "$(dirname "$0")/../.."
OUT=$1
FMU=${2:-fmu/NoseGearShimmy.fmu}
SHIMMY=${SHIMMY_BIN:-target/release/shimmy}
mkdir -p "$OUT"

# Wall-clock lines ("computed in 0.029 s", "in 0.006 s") are the only output that may differ.
run() {
    local name=$1; shift
    "$SHIMMY" "$@" > "$OUT/$name.out" 2> "$OUT/$name.err" || echo "exit $?" >> "$OUT/$name.err"
    sed -i -E 's/ in [0-9.]+ s/ in (time) s/' "$OUT/$name.out" "$OUT/$name.err"
}

run simulate_somieski    simulate --speed 30 --duration 1 --csv "$OUT/simulate_somieski.csv"
run simulate_vs          simulate --tyre von-schlippe --speed 25 --duration 1 --csv "$OUT/simulate_vs.csv"
run simulate_ramp        simulate --speed-ramp 10:40 --duration 3 --csv "$OUT/simulate_ramp.csv"
run simulate_vs_k2       simulate --tyre von-schlippe --set vonSchlippeKinematics=2 --speed 50 --duration 0.5 --csv "$OUT/simulate_vs_k2.csv"
run simulate_mf          simulate --tyre magic-formula --speed 30 --duration 1 --csv "$OUT/simulate_mf.csv"
run simulate_mf_ey       simulate --tyre magic-formula --set mfEy=-0.5 --set mfEz=0.3 --speed-ramp 15:35 --duration 1 --csv "$OUT/simulate_mf_ey.csv"
run hopf_mf              hopf --tyre magic-formula --json
run bifurcation_mf       bifurcation --tyre magic-formula --from 5 --to 60 --csv "$OUT/bifurcation_mf.csv"
run hopf_somieski        hopf --json
run hopf_vs              hopf --tyre von-schlippe --json
run hopf_linear          hopf --set b1=1e5 --set b2=0 --set b3=0 --json
run bifurcation_somieski bifurcation --from 5 --to 60 --csv "$OUT/bifurcation_somieski.csv"
run bifurcation_vs       bifurcation --tyre von-schlippe --from 5 --to 60 --csv "$OUT/bifurcation_vs.csv"
run onset_curve_sigma    onset-curve --param sigma --from 0.15 --to 0.45 --csv "$OUT/onset_curve_sigma.csv"
run bad_parameter        simulate --speed 30 --set sigma=-1
run bad_tyre             hopf --tyre pacejka
run help_hopf            hopf --help

if [ -f "$FMU" ]; then
    unzip -p "$FMU" modelDescription.xml > "$OUT/modelDescription.xml"
    unzip -p "$FMU" documentation/index.html > "$OUT/index.html"
    FMU3=${FMU%.fmu}-fmi3.fmu
    if [ -f "$FMU3" ]; then
        unzip -p "$FMU3" modelDescription.xml > "$OUT/modelDescription-fmi3.xml"
    fi
    .venv/bin/python - "$FMU" "$OUT" <<'PY'
import sys
import numpy as np
from fmpy import simulate_fmu
fmu, out = sys.argv[1], sys.argv[2]
cases = {
    "fmu_somieski_1ms": dict(start_values={"V": 30.0}, output_interval=1e-3),
    "fmu_vs_1ms": dict(start_values={"V": 30.0, "tyreModel": 2}, output_interval=1e-3),
    "fmu_vs_20ms": dict(start_values={"V": 25.0, "tyreModel": 2}, output_interval=2e-2),
}
for name, kw in cases.items():
    r = simulate_fmu(fmu, stop_time=1.0, output=["psi", "y", "Fy", "Mz", "s"], **kw)
    with open(f"{out}/{name}.txt", "w") as f:
        for row in r:
            f.write(" ".join(float(v).hex() for v in row) + "\n")

# The serialized FMU state after 0.5 s of each tyre model: its bytes are the format.
import shutil
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
md = read_model_description(fmu)
unzipped = extract(fmu)
vr = {v.name: v.valueReference for v in md.modelVariables}
for tyre in (1, 2, 3):
    s = FMU2Slave(guid=md.guid, unzipDirectory=unzipped,
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="snapshot")
    s.instantiate()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.setInteger([vr["tyreModel"]], [tyre])
    s.setReal([vr["V"]], [30.0])
    s.exitInitializationMode()
    for i in range(50):
        s.doStep(i * 0.01, 0.01)
    state = s.serializeFMUstate(s.getFMUstate())
    with open(f"{out}/fmu_state_tyre{tyre}.hex", "w") as f:
        f.write(bytes(state).hex() + "\n")
    s.terminate()
    s.freeInstance()
shutil.rmtree(unzipped, ignore_errors=True)
PY
fi
echo "snapshot written to $OUT"
