#!/usr/bin/env bash
# Memory checking under valgrind memcheck: zero errors and zero definite/indirect leaks.
#
#  1. C driver (tests/memcheck/cycles.c, official FMI 2.0 typedefs from FMPy's headers)
#     dlopen()s the cdylib: MEMCHECK_CYCLES (default 1000) instantiate / initialise /
#     simulate / ramp / get-serialize-deserialize-set FMU state / refused calls / free
#     cycles, alternating both tyre models (every 10th also Reset, a discarded step,
#     a refused instantiation).
#  2. The same driver with MEMCHECK_RELOADS (default 20) dlopen/dlclose rounds of 5
#     cycles: statics the library never frees would show as definite leaks.
#  3. Rust test binaries: the fuzz harness (MEMCHECK_FUZZ_ITERATIONS sequences, default
#     40), the regression tests and the 8-thread concurrency test (shortened).
#  3b. FMI 3.0: the C master on FMPy's official fmi3Functions.h (tests/c/master3.c) on
#     the FMI 3.0 FMU's own x86_64-linux binary, every tyre model; the FMI 3.0 fuzz
#     harness (MEMCHECK_FMI3_FUZZ_ITERATIONS sequences, default 40) and API tests.
#  4. FMPy: python loads the packaged FMU (simulate_fmu with both tyre models, FMU
#     state round trip), MEMCHECK_FMPY_RUNS times (default 1). Python's own reports are
#     suppressed with (a) suppressions generated on this machine from a baseline run of
#     the same Python/FMPy/numpy that never loads the FMU and (b) tests/memcheck/python.supp.
#
# Needs valgrind, a C compiler, python3; uses .venv (created like tests/run_all.sh) and
# $CARGO_TARGET_DIR (default target). Usage: bash tests/memcheck.sh
set -euo pipefail
cd "$(dirname "$0")/.."

TARGET=${CARGO_TARGET_DIR:-target}
CYCLES=${MEMCHECK_CYCLES:-1000}
RELOADS=${MEMCHECK_RELOADS:-20}
FUZZ_ITERATIONS_MC=${MEMCHECK_FUZZ_ITERATIONS:-40}
FMPY_RUNS=${MEMCHECK_FMPY_RUNS:-1}
FMI3_FUZZ_ITERATIONS_MC=${MEMCHECK_FMI3_FUZZ_ITERATIONS:-40}
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT

VG=(valgrind --tool=memcheck --leak-check=full --show-leak-kinds=definite,indirect
    --errors-for-leak-kinds=definite,indirect --error-exitcode=99 --num-callers=40)

step() { printf '\n==> memcheck: %s\n' "$*"; }

command -v valgrind >/dev/null || { echo "valgrind not found" >&2; exit 1; }
if [ ! -x .venv/bin/python ]; then
    python3 -m venv .venv
    .venv/bin/python -m pip install --quiet --disable-pip-version-check -r tests/python/requirements.txt
fi

FMU=${MEMCHECK_FMU:-fmu/NoseGearShimmy.fmu}
step "build (release): test binaries; the FMU if $FMU is missing"
cargo build --release --quiet
FMU3=${MEMCHECK_FMU3:-${FMU%.fmu}-fmi3.fmu}
if [ ! -f "$FMU" ]; then
    cargo run --release --quiet -- fmu --out "$FMU" --out3 "$FMU3" >/dev/null
elif [ ! -f "$FMU3" ]; then # an FMU packaged before the FMI 3.0 one existed: keep it
    cargo run --release --quiet -- fmu --out "$WORK/unused.fmu" --out3 "$FMU3" >/dev/null
fi
mapfile -t TESTS < <(cargo test --release --workspace --no-run --message-format=json 2>/dev/null |
    grep -o '"executable":"[^"]*"' | cut -d'"' -f4)
exe() { printf '%s\n' "${TESTS[@]}" | grep "/$1-" | head -1; }
# The library importers get: the FMU's own linux64 binary (the portable one when the FMU
# was built by fmu/build.sh), not the one cargo left in target/.
.venv/bin/python -m zipfile -e "$FMU" "$WORK/fmu"
LIB="$WORK/fmu/binaries/linux64/NoseGearShimmy.so"
GUID=$(grep -o 'guid="[^"]*"' modelDescription/modelDescription.xml | head -1 | cut -d'"' -f2)
HEADERS=$(.venv/bin/python -c 'import fmpy, os; print(os.path.join(os.path.dirname(fmpy.__file__), "c-code"))')
CC=$(command -v cc || command -v gcc)
"$CC" -std=c99 -D_POSIX_C_SOURCE=200809L -O1 -g -Wall -Wextra -Werror -I "$HEADERS" \
    tests/memcheck/cycles.c -o "$WORK/cycles" -ldl

step "C driver: $CYCLES cycles, both tyre models"
"${VG[@]}" "$WORK/cycles" "$LIB" "$GUID" "$CYCLES"

step "C driver: $RELOADS dlopen/dlclose rounds of 5 cycles"
"${VG[@]}" "$WORK/cycles" "$LIB" "$GUID" 5 "$RELOADS"

step "fuzz harness: $FUZZ_ITERATIONS_MC sequences (+ corpus)"
FUZZ_ITERATIONS=$FUZZ_ITERATIONS_MC "${VG[@]}" "$(exe fuzz_api)" --test-threads=1 -q

step "regression tests"
"${VG[@]}" "$(exe fuzz_regressions)" --test-threads=1 -q

step "concurrency: 8 threads (shortened)"
CONCURRENCY_CASES=8 CONCURRENCY_SECONDS=1 "${VG[@]}" "$(exe concurrency)" -q

step "FMI 3.0: C master on fmi3Functions.h, every tyre model"
.venv/bin/python -m zipfile -e "$FMU3" "$WORK/fmu3"
LIB3="$WORK/fmu3/binaries/x86_64-linux/NoseGearShimmy.so"
TOKEN=$(.venv/bin/python -c 'import sys, zipfile, re; print(re.search(r"instantiationToken=\"([^\"]*)\"", zipfile.ZipFile(sys.argv[1]).read("modelDescription.xml").decode()).group(1))' "$FMU3")
"$CC" -std=c99 -D_POSIX_C_SOURCE=200809L -O1 -g -Wall -Wextra -Werror -I "$HEADERS" \
    tests/c/master3.c -o "$WORK/master3" -ldl -lm
for tyre in 1 2 3; do
    "${VG[@]}" "$WORK/master3" "$LIB3" "$TOKEN" "$tyre" 30 0.5 0.001 >/dev/null
done

step "FMI 3.0: fuzz harness ($FMI3_FUZZ_ITERATIONS_MC sequences) and API tests"
FMI3_FUZZ_ITERATIONS=$FMI3_FUZZ_ITERATIONS_MC "${VG[@]}" "$(exe fmi3_fuzz)" --test-threads=1 -q
"${VG[@]}" "$(exe fmi3_api)" --test-threads=1 -q

step "FMPy: simulate_fmu x2 tyre models + state round trip, $FMPY_RUNS run(s)"
PYTHONMALLOC=malloc valgrind --tool=memcheck --leak-check=full \
    --show-leak-kinds=definite,indirect --gen-suppressions=all --num-callers=40 \
    --log-file="$WORK/baseline.log" .venv/bin/python tests/memcheck/fmpy_run.py "$FMU" baseline
awk '/^\{/{p=1} p{print} /^\}/{p=0}' "$WORK/baseline.log" > "$WORK/baseline.supp"
echo "baseline (FMU never loaded): $(grep -c '^{' "$WORK/baseline.supp") Python-side reports suppressed"
PYTHONMALLOC=malloc "${VG[@]}" --suppressions="$WORK/baseline.supp" \
    --suppressions=tests/memcheck/python.supp \
    .venv/bin/python tests/memcheck/fmpy_run.py "$FMU" "$FMPY_RUNS"

step "all memcheck runs: 0 errors, 0 definite/indirect leaks"
