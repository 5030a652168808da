#!/usr/bin/env bash
# Runs every check of the project from a clean clone, in two stages so that a broken
# test fails in minutes:
#   1. formatting, lints, the documentation build and the Rust tests (fuzzing, soak,
#      threads and determinism in bounded form) against the native build;
#   2. the FMU for linux64 and win64 (fmu/build.sh), the packaging tests that need the
#      cross toolchains, the win64 binary under Wine, valgrind memcheck, and the Python
#      package with the FMPy / C-master / co-simulation suite.
# Creates its own Python environment in .venv (pinned versions); needs the Rust
# toolchain, a C compiler, python3 and valgrind, and installs the cross toolchains,
# Wine and libtbb12 from Debian's packages when run as root (fmu/build.sh and below say
# what).
set -euo pipefail
cd "$(dirname "$0")/.."

step() { printf '\n==> %s\n' "$*"; }
started=$SECONDS
stage() { printf '\n==== stage %s (%d s so far)\n' "$*" $((SECONDS - started)); }

# The tests of tests/fmu_packaging.rs that package a win64 DLL built by mingw-w64: in
# stage 2, after fmu/build.sh has installed it.
CROSS_TESTS=(multi_platform_fmu_has_the_standard_layout files_that_are_not_the_platforms_shared_library_are_refused)
skip_cross=()
for t in "${CROSS_TESTS[@]}"; do skip_cross+=(--skip "$t"); done

stage "1: formatting, lints, documentation, Rust tests"

step "cargo fmt --check"
cargo fmt --all -- --check

step "cargo clippy --all-targets -- -D warnings"
cargo clippy --release --workspace --all-targets -- -D warnings

step "the FMI layer with one standard each (features fmi2, fmi3)"
for feature in fmi2 fmi3; do
    cargo clippy --release --quiet -p fmi-layer --no-default-features --features "$feature" -- -D warnings
done

step "cargo doc"
RUSTDOCFLAGS="-D warnings" cargo doc --release --workspace --no-deps --quiet

step "cargo test --release (all but the cross-toolchain packaging tests)"
# The native library first (target/release/libshimmy_fmu.so): the C-API tests load it.
cargo build --release --quiet --workspace
cargo test --release --workspace -- "${skip_cross[@]}"

step "benchmarks compile"
cargo bench --workspace --no-run --quiet

stage "2: the FMU's platforms, Wine, memcheck, Python"

step "Python environment (.venv)"
if [ ! -x .venv/bin/python ]; then
    python3 -m venv .venv
fi
.venv/bin/python -m pip install --quiet --disable-pip-version-check -r tests/python/requirements.txt

step "Debian's libtbb12, which ecospy's native library links (tests/python/test_ecos.py)"
if ! .venv/bin/python -c 'import ctypes; ctypes.CDLL("libtbb.so.12")' 2>/dev/null; then
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
        apt-get update -qq
        DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libtbb12 >/dev/null
    else
        echo "tests/run_all.sh: the ecos tests need Debian's libtbb12: apt-get install libtbb12" >&2
        exit 1
    fi
fi

step "build the FMUs (the gear and the example aircraft) for linux64 (glibc 2.17) and win64: bash fmu/build.sh"
# The cross builds' target directory lives outside the clone, so that a warm machine
# rebuilds only this project's crates and not the Windows standard library.
export SHIMMY_CROSS_TARGET_DIR=${SHIMMY_CROSS_TARGET_DIR:-${XDG_CACHE_HOME:-$HOME/.cache}/nose-gear-shimmy/cross-target}
bash fmu/build.sh
# The native library too (target/release/libshimmy_fmu.so): the tests compare the
# packaged binaries with it. Built with the whole workspace, whose features the packaging
# step above already unified, so nothing is compiled twice.
cargo build --release --quiet --workspace

step "Wine, to run the win64 binary"
if [ ! -x /usr/lib/wine/wine64 ]; then
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
        apt-get update -qq
        DEBIAN_FRONTEND=noninteractive apt-get install -y -qq wine64 wine >/dev/null
    else
        echo "tests/run_all.sh: the win64 tests need Debian's wine64: apt-get install wine64 wine" >&2
        exit 1
    fi
fi
/usr/lib/wine/wine64 --version

step "the cross-toolchain packaging tests"
cargo test --release --test fmu_packaging -- "${CROSS_TESTS[@]}"

step "memory checking (valgrind memcheck)"
bash tests/memcheck.sh

step "the Python package (crates/python) into .venv: maturin build (manylinux2014), pip install"
# One abi3 wheel (CPython >= 3.9) from the pinned maturin, linked by zig (installed into
# .venv by fmu/build.sh) against glibc 2.17's symbols, so that it installs on the
# enterprise Linux a cluster's workers run (RHEL/CentOS 7 and newer): the wheel that is
# tested is the one a user would ship. Built in the cross builds' target directory, which
# outlives the clone: a warm machine recompiles only this project's crates.
rm -rf target/python-wheel
PATH="$PWD/.venv/bin:$PATH" .venv/bin/maturin build --release --quiet --zig --compatibility manylinux2014 \
    -m crates/python/Cargo.toml --target-dir "$SHIMMY_CROSS_TARGET_DIR" --out target/python-wheel
.venv/bin/python -m pip install --quiet --disable-pip-version-check --force-reinstall --no-deps \
    target/python-wheel/nose_gear_shimmy-*.whl

stage "2, last: FMPy, C-master and co-simulation tests"
step "FMPy and C-master tests"
SHIMMY_BIN="$PWD/target/release/shimmy" .venv/bin/python -m pytest -q tests/python
