#!/usr/bin/env bash
# Runs every check of the project from a clean clone: formatting, lints, the Rust
# tests (fuzzing, soak, threads and determinism in bounded form), the documentation
# build, the FMU build, the FMPy / C-master test suite and valgrind memcheck.
# Creates its own Python environment in .venv (pinned versions); needs only the Rust
# toolchain, a C compiler, python3 and valgrind.
set -euo pipefail
cd "$(dirname "$0")/.."

step() { printf '\n==> %s\n' "$*"; }

step "Python environment (.venv)"
if [ ! -x .venv/bin/python ]; then
    python3 -m venv .venv
fi
.venv/bin/python -m pip install --quiet --disable-pip-version-check -r tests/python/requirements.txt

step "cargo fmt --check"
cargo fmt --all -- --check

step "cargo clippy --all-targets -- -D warnings"
cargo clippy --release --workspace --all-targets -- -D warnings

step "cargo doc"
RUSTDOCFLAGS="-D warnings" cargo doc --release --workspace --no-deps --quiet

step "build the FMU: cargo run --release -- fmu"
cargo run --release --quiet -- fmu

step "cargo test --release"
cargo test --release --workspace

step "benchmarks compile"
cargo bench --workspace --no-run --quiet

step "memory checking (valgrind memcheck)"
bash tests/memcheck.sh

step "FMPy and C-master tests"
SHIMMY_BIN="$PWD/target/release/shimmy" .venv/bin/python -m pytest -q tests/python
