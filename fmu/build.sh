#!/usr/bin/env bash
# Builds fmu/NoseGearShimmy.fmu with a binary for every tested platform:
#
#   linux64  x86-64 Linux with glibc 2.17 or later (RHEL/CentOS 7 and newer): the FMU
#            crate linked by cargo-zigbuild against glibc 2.17's symbols, with zig from PyPI.
#   win64    x86-64 Windows 7 or later: Debian's rustc-web with the standard library
#            built from its source (rust-web-src) for x86_64-win7-windows-gnu, linked by
#            mingw-w64 with the C runtime and unwinder static, so the DLL imports only
#            DLLs that ship with Windows.
#
# then packages both with `shimmy fmu`, which checks each binary (format, machine, the 34
# FMI exports) and runs the linux64 one. The tests (tests/run_all.sh) run both.
#
# Then the same for the example aircraft (crates/aircraft-fmu): its library cross-built the
# same two ways, packaged as fmu/TaxiingAircraft.fmu (FMI 2.0) and
# fmu/TaxiingAircraft-fmi3.fmu (FMI 3.0) by the crate's example `package` (the FMI layer's
# package::write_fmu), which checks the request but not the binaries' headers: the reading
# of those is the root crate's, behind `shimmy fmu`. tests/python/test_aircraft_platforms.py
# checks them with binutils and runs both binaries.
#
# What it needs is installed by package name when missing: Debian's gcc-mingw-w64-x86-64,
# rustc-web, cargo-web and rust-web-src through apt-get (as root), and cargo-zigbuild and
# ziglang from PyPI into .venv. Without root it names the packages and stops.
#
# usage: bash fmu/build.sh [--out PATH] [--aircraft-out PATH] [--no-install]
#   --out           the gear's FMI 2.0 archive (default fmu/NoseGearShimmy.fmu; FMI 3.0 beside it)
#   --aircraft-out  the aircraft's FMI 2.0 archive (default fmu/TaxiingAircraft.fmu; FMI 3.0
#                   beside it as TaxiingAircraft-fmi3.fmu)
# environment: SHIMMY_CROSS_TARGET_DIR, the cargo target directory of the cross builds
#   (default target/cross); tests/run_all.sh keeps it outside the clone, so that a warm
#   machine rebuilds only this project's crates, not the standard library.
set -euo pipefail
cd "$(dirname "$0")/.."
# cargo may hand its stdin to the `rustc -` it runs to learn a target's properties, and
# caches a failed answer in the target directory's .rustc_info.json, which the cross builds
# share with every other run on the machine (SHIMMY_CROSS_TARGET_DIR): run with stdin
# closed, and neither trust nor write that cache (a few rustc probes more per build).
exec </dev/null
export CARGO_CACHE_RUSTC_INFO=0

OUT=fmu/NoseGearShimmy.fmu
AIRCRAFT_OUT=fmu/TaxiingAircraft.fmu
INSTALL=1
while [ $# -gt 0 ]; do
    case "$1" in
        --out) OUT=$2; shift 2 ;;
        --aircraft-out) AIRCRAFT_OUT=$2; shift 2 ;;
        --no-install) INSTALL=0; shift ;;
        *) echo "fmu/build.sh: unknown option $1 (usage: bash fmu/build.sh [--out PATH] [--aircraft-out PATH] [--no-install])" >&2; exit 2 ;;
    esac
done

CROSS=${SHIMMY_CROSS_TARGET_DIR:-$PWD/target/cross}
# Where Debian puts the win64 toolchain (overridable so that the tests can show what a
# machine without it is told).
DEBIAN_BIN=${SHIMMY_DEBIAN_BIN:-/usr/bin}
RUST_SRC=${SHIMMY_DEBIAN_RUST_SRC:-/usr/lib/rustlib/src/rust/library}
LINUX_TARGET=x86_64-unknown-linux-gnu
GLIBC=2.17
WINDOWS_TARGET=x86_64-win7-windows-gnu
# The Debian toolchain for win64, kept apart from the rustup one used for everything else.
DEBIAN_RUST=(env "PATH=$DEBIAN_BIN:/usr/bin:/bin" "RUSTC=$DEBIAN_BIN/rustc" RUSTC_BOOTSTRAP=1
    "CARGO_TARGET_X86_64_WIN7_WINDOWS_GNU_LINKER=$DEBIAN_BIN/x86_64-w64-mingw32-gcc" "$DEBIAN_BIN/cargo")

say() { printf '==> fmu/build.sh: %s\n' "$*"; }
fail() { printf 'fmu/build.sh: %s\n' "$*" >&2; exit 1; }

# --- what the win64 route needs: a file each, and the Debian package that has it ---
missing=()
[ -x "$DEBIAN_BIN/x86_64-w64-mingw32-gcc" ] || missing+=(gcc-mingw-w64-x86-64)
[ -x "$DEBIAN_BIN/rustc" ] && "$DEBIAN_BIN/rustc" --print target-list 2>/dev/null | grep -qx "$WINDOWS_TARGET" \
    || missing+=(rustc-web)
[ -x "$DEBIAN_BIN/cargo" ] || missing+=(cargo-web)
[ -d "$RUST_SRC/std" ] || missing+=(rust-web-src)
if [ ${#missing[@]} -gt 0 ]; then
    if [ "$INSTALL" = 1 ] && [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
        say "installing Debian packages ${missing[*]}"
        apt-get update -qq
        DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}" >/dev/null
    else
        fail "the win64 build needs Debian's ${missing[*]}: install them with apt-get install ${missing[*]}"
    fi
fi
rustc_version=$("$DEBIAN_BIN/rustc" --version | cut -d' ' -f2)
src_version=$(dpkg-query -W -f='${Version}' rust-web-src 2>/dev/null | cut -d+ -f1 || true)
if [ -n "$src_version" ] && [ "$src_version" != "$rustc_version" ]; then
    fail "$DEBIAN_BIN/rustc is $rustc_version but rust-web-src is $src_version: install matching rustc-web and rust-web-src"
fi

# --- what the linux64 route needs: cargo-zigbuild and zig, pinned, in .venv ---
if [ ! -x .venv/bin/python ]; then
    python3 -m venv .venv || fail "python3 -m venv failed: install Debian's python3-venv"
fi
if ! .venv/bin/python -m pip install --quiet --disable-pip-version-check -r fmu/requirements-build.txt; then
    fail "could not install fmu/requirements-build.txt (cargo-zigbuild, ziglang) from PyPI into .venv"
fi

started=$SECONDS
say "linux64: cargo zigbuild --target $LINUX_TARGET.$GLIBC (glibc $GLIBC symbols)"
PATH="$PWD/.venv/bin:$PATH" CARGO_PROFILE_RELEASE_STRIP=symbols \
    cargo zigbuild --quiet --release -p shimmy-fmu --lib --target "$LINUX_TARGET.$GLIBC" --target-dir "$CROSS"
LINUX_LIB=$CROSS/$LINUX_TARGET/release/libshimmy_fmu.so

say "win64: $DEBIAN_BIN/cargo build --target $WINDOWS_TARGET -Zbuild-std (rustc $rustc_version, mingw-w64)"
CARGO_PROFILE_RELEASE_STRIP=symbols \
    "${DEBIAN_RUST[@]}" build --quiet --release -p shimmy-fmu --lib --target "$WINDOWS_TARGET" \
    -Zbuild-std=std,panic_unwind --target-dir "$CROSS"
WINDOWS_LIB=$CROSS/$WINDOWS_TARGET/release/shimmy_fmu.dll
say "cross builds took $((SECONDS - started)) s"

say "packaging: shimmy fmu --binary linux64=… --binary win64=…"
cargo run --release --quiet -- fmu --out "$OUT" --binary "linux64=$LINUX_LIB" --binary "win64=$WINDOWS_LIB"

# --- the example aircraft: the same two cross builds, its own packaging ---
started=$SECONDS
say "aircraft linux64: cargo zigbuild -p shimmy-aircraft-fmu --target $LINUX_TARGET.$GLIBC"
PATH="$PWD/.venv/bin:$PATH" CARGO_PROFILE_RELEASE_STRIP=symbols \
    cargo zigbuild --quiet --release -p shimmy-aircraft-fmu --lib --target "$LINUX_TARGET.$GLIBC" --target-dir "$CROSS"
AIRCRAFT_LINUX_LIB=$CROSS/$LINUX_TARGET/release/libshimmy_aircraft_fmu.so

say "aircraft win64: $DEBIAN_BIN/cargo build -p shimmy-aircraft-fmu --target $WINDOWS_TARGET -Zbuild-std"
CARGO_PROFILE_RELEASE_STRIP=symbols \
    "${DEBIAN_RUST[@]}" build --quiet --release -p shimmy-aircraft-fmu --lib --target "$WINDOWS_TARGET" \
    -Zbuild-std=std,panic_unwind --target-dir "$CROSS"
AIRCRAFT_WINDOWS_LIB=$CROSS/$WINDOWS_TARGET/release/shimmy_aircraft_fmu.dll
say "aircraft cross builds took $((SECONDS - started)) s"

say "aircraft packaging: the example package of shimmy-aircraft-fmu --binary linux64=… --binary win64=…"
# Built as `cargo test --release --workspace` (tests/run_all.sh, stage 1) builds it: the
# bench profile (which `test --release` uses) with the whole workspace's features, so that
# after the tests nothing is compiled again; `cargo run --release -p shimmy-aircraft-fmu`
# would compile the FMI layer and its dependencies once more for other features.
PACKAGER=$(cargo build --quiet --profile bench --workspace --example package --message-format=json-render-diagnostics \
    | .venv/bin/python -c 'import json, sys
for line in sys.stdin:
    m = json.loads(line)
    if m.get("reason") == "compiler-artifact" and m["target"]["name"] == "package" and m.get("executable"):
        print(m["executable"])')
[ -x "$PACKAGER" ] || fail "the aircraft's packager (crates/aircraft-fmu/examples/package.rs) was not built"
"$PACKAGER" --out "$AIRCRAFT_OUT" --binary "linux64=$AIRCRAFT_LINUX_LIB" --binary "win64=$AIRCRAFT_WINDOWS_LIB"
say "the aircraft's builds and packaging took $((SECONDS - started)) s"
