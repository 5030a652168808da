"""The example aircraft's archives as fmu/build.sh writes them (fmu/TaxiingAircraft.fmu and
fmu/TaxiingAircraft-fmi3.fmu), each with a linux64 and a win64 binary, checked and run as
tests/python/test_platforms.py does the gear's: both archives valid (FMPy, fmutool); linux64
linked against glibc 2.17's symbols at most, and giving the native build's results; win64 a
PE32+ DLL exporting exactly the FMI 2.0 and 3.0 functions and importing only DLLs that ship
with Windows; and the win64 DLL run under Wine by a C master giving the linux64 library's
outputs, run by the same master compiled natively, to the last bit: through FMI 2.0
(tests/c/ode_master.c) and FMI 3.0 (tests/c/ode_master3.c), the generic masters of an FMU
of reals, which take every number as its IEEE-754 bits.
"""
import os
import re
import struct
import subprocess
import zipfile

import fmpy
import fmpy.validation
import numpy as np
import pytest

from conftest import ROOT, build_c_master
from test_binary import FMI2_CS_FUNCTIONS
from test_fmutool import check
from test_platforms import (MAX_BYTES, MAX_GLIBC, MINGW_GCC, MINGW_OBJDUMP, WINDOWS_SYSTEM_DLLS, WINE,
                            fmi3_functions, objdump, pe_exports, pe_imports)

IDENTIFIER = "TaxiingAircraft"
ARCHIVES = {"2.0": os.path.join(ROOT, "fmu", f"{IDENTIFIER}.fmu"),
            "3.0": os.path.join(ROOT, "fmu", f"{IDENTIFIER}-fmi3.fmu")}
# The binary folders of each standard's archive (FMI 2.0's platforms, FMI 3.0's
# architecture-system pairs).
FOLDERS = {"2.0": {"linux64": "linux64", "win64": "win64"},
           "3.0": {"linux64": "x86_64-linux", "win64": "x86_64-windows"}}
SUFFIX = {"linux64": "so", "win64": "dll"}

# A taxi run with non-trivial dynamics: accelerating from 20 m/s with a side-slip at the
# start, the nose wheel steered left, a lateral force and a yaw moment from the gear; 2000
# steps of 1 ms.
PARAMETERS = {"taxiSpeed0": 20.0, "lateralVelocity0": 0.5}
INPUTS = {"acceleration": 0.5, "steeringCommand": 0.05, "FyAirframe": 500.0, "MzAirframe": 100.0}
OUTPUTS = ["yawRate", "y", "heading", "vLat", "V", "lateralVelocity", "x", "Fz", "steeringAngle"]
STEPS, STEP = 2000, 1e-3


def bits(x):
    """The 16 hex digits of a double's IEEE-754 bits, as the masters read and print them."""
    return struct.pack(">d", x).hex()


def from_bits(hex_digits):
    return struct.unpack(">d", bytes.fromhex(hex_digits))[0]


@pytest.fixture(scope="module")
def archives():
    for path in ARCHIVES.values():
        if not os.path.isfile(path):
            pytest.fail(f"{path} not found: build the aircraft's archives with `bash fmu/build.sh`")
    return ARCHIVES


@pytest.fixture(scope="module")
def unpacked(archives, tmp_path_factory):
    """Each archive unpacked, with its model description."""
    out = {}
    for version, path in archives.items():
        d = tmp_path_factory.mktemp(f"aircraft-{version}")
        with zipfile.ZipFile(path) as z:
            z.extractall(d)
        out[version] = (d, fmpy.read_model_description(path))
    return out


def binary(unpacked, version, platform):
    d, _ = unpacked[version]
    return str(d / "binaries" / FOLDERS[version][platform] / f"{IDENTIFIER}.{SUFFIX[platform]}")


@pytest.fixture(scope="module")
def so_path(unpacked):
    return binary(unpacked, "2.0", "linux64")


@pytest.fixture(scope="module")
def dll_path(unpacked):
    return binary(unpacked, "2.0", "win64")


def scenario_arguments(md, steps=STEPS, parameters=PARAMETERS, inputs=INPUTS, outputs=OUTPUTS):
    """The master's arguments after LIBRARY: TOKEN STEPS STEP -p … -u … -y …, value
    references from the model description."""
    vr = {v.name: v.valueReference for v in md.modelVariables}
    args = [md.guid, str(steps), bits(STEP)]
    for flag, values in (("-p", parameters), ("-u", inputs)):
        for name, value in values.items():
            args += [flag, f"{vr[name]}={bits(value)}"]
    for name in outputs:
        args += ["-y", str(vr[name])]
    return args


def parse(stdout, md, outputs=OUTPUTS):
    """The master's output: {name: array over the communication points 0..STEPS}, the
    number of replayed steps, and whether it ended with OK."""
    name = {v.valueReference: v.name for v in md.modelVariables}
    series = {n: [] for n in outputs}
    replayed, ok = None, False
    for line in stdout.replace("\r\n", "\n").splitlines():
        words = line.split()
        if not words:
            continue
        if re.fullmatch(r"y\d+", words[0]) and len(words) == 3:
            values = series[name[int(words[0][1:])]]
            assert int(words[1]) == len(values), line
            values.append(from_bits(words[2]))
        elif words[0] == "replayed":
            replayed = int(words[1])
        elif words == ["OK"]:
            ok = True
    return {n: np.array(v) for n, v in series.items()}, replayed, ok


@pytest.fixture(scope="module")
def linux_masters(tmp_path_factory):
    d = tmp_path_factory.mktemp("aircraft-linux-masters")
    return {"2.0": build_c_master(d, "cc", "ode_master"), "3.0": build_c_master(d, "cc", "ode_master3")}


@pytest.fixture(scope="module")
def windows_masters(tmp_path_factory):
    d = tmp_path_factory.mktemp("aircraft-windows-masters")
    return {"2.0": build_c_master(d, MINGW_GCC, "ode_master"), "3.0": build_c_master(d, MINGW_GCC, "ode_master3")}


@pytest.fixture(scope="module")
def wine_env(tmp_path_factory):
    if not os.access(WINE, os.X_OK):
        pytest.fail(f"{WINE} not found: install Debian's wine64 (apt-get install wine64 wine)")
    return dict(os.environ, WINEPREFIX=str(tmp_path_factory.mktemp("aircraft-wineprefix")), WINEDEBUG="-all")


def run_linux(master, library, args):
    out = subprocess.run([master, library, *args], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr
    return out.stdout


def run_windows(master, dll, args, env):
    # The DLL under its FMI name, beside the master, as an importer unpacks it.
    here = os.path.dirname(master)
    with open(dll, "rb") as src, open(os.path.join(here, f"{IDENTIFIER}.dll"), "wb") as dst:
        dst.write(src.read())
    out = subprocess.run([WINE, master, f"{IDENTIFIER}.dll", *args], capture_output=True, text=True,
                         cwd=here, env=env, timeout=300)
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr
    return out.stdout.replace("\r\n", "\n")


# --- the archives ---------------------------------------------------------------------------

@pytest.mark.parametrize("version", ["2.0", "3.0"])
def test_each_archive_carries_a_linux64_and_a_win64_binary(archives, version):
    with zipfile.ZipFile(archives[version]) as z:
        names = z.namelist()
    binaries = sorted(n for n in names if n.startswith("binaries/"))
    assert binaries == sorted(f"binaries/{FOLDERS[version][p]}/{IDENTIFIER}.{SUFFIX[p]}" for p in SUFFIX)
    assert "modelDescription.xml" in names


def test_both_archives_carry_the_same_libraries(unpacked):
    for platform in SUFFIX:
        with open(binary(unpacked, "2.0", platform), "rb") as a, open(binary(unpacked, "3.0", platform), "rb") as b:
            assert a.read() == b.read(), platform


@pytest.mark.parametrize("version", ["2.0", "3.0"])
def test_each_archive_validates_and_passes_fmutool(archives, version):
    assert fmpy.validation.validate_fmu(archives[version]) == []
    status, records = check(archives[version])
    assert status == 0, records
    assert [r for r in records if r[0] != "INFO"] == []


# --- linux64 --------------------------------------------------------------------------------

def test_linux64_needs_at_most_glibc_2_17(so_path):
    text = objdump("objdump", "-T", so_path)
    versions = {tuple(int(p) for p in v.split(".")) for v in re.findall(r"\bGLIBC_([0-9.]+)\b", text)}
    assert versions, "no versioned glibc symbol found: not a glibc-linked library?"
    newest = max(versions)
    assert newest <= MAX_GLIBC, f"needs GLIBC_{'.'.join(map(str, newest))}"


def test_linux64_is_a_small_x86_64_shared_object(so_path):
    text = objdump("objdump", "-f", so_path)
    assert "file format elf64-x86-64" in text and "DYNAMIC" in text
    assert os.path.getsize(so_path) <= MAX_BYTES


def test_linux64_equals_the_native_build_in_the_c_master(linux_masters, so_path, unpacked):
    target = os.environ.get("CARGO_TARGET_DIR", os.path.join(ROOT, "target"))
    native = os.path.join(target, "release", "libshimmy_aircraft_fmu.so")
    if not os.path.isfile(native):
        pytest.fail(f"{native} not found: run `cargo build --release -p shimmy-aircraft-fmu`")
    args = scenario_arguments(unpacked["2.0"][1])
    assert run_linux(linux_masters["2.0"], so_path, args) == run_linux(linux_masters["2.0"], native, args)


# --- win64 ----------------------------------------------------------------------------------

def test_win64_is_a_small_pe32plus_x86_64_dll(dll_path):
    text = objdump(MINGW_OBJDUMP, "-p", dll_path)
    assert "file format pei-x86-64" in text
    assert re.search(r"Magic\s+020b\s+\(PE32\+\)", text)
    assert "DLL" in text.split("Characteristics", 1)[1].split("\n\n", 1)[0]
    assert os.path.getsize(dll_path) <= MAX_BYTES


def test_win64_exports_exactly_the_fmi2_and_fmi3_functions(dll_path):
    assert sorted(pe_exports(dll_path)) == sorted(FMI2_CS_FUNCTIONS + fmi3_functions())


def test_win64_imports_only_windows_system_dlls(dll_path):
    imports = {d.lower() for d in pe_imports(dll_path)}
    assert "kernel32.dll" in imports
    assert imports <= WINDOWS_SYSTEM_DLLS, f"not part of Windows: {sorted(imports - WINDOWS_SYSTEM_DLLS)}"


@pytest.fixture(scope="module")
def linux_runs(linux_masters, unpacked):
    """The scenario on the linux64 library of each archive, by the native masters."""
    return {v: run_linux(linux_masters[v], binary(unpacked, v, "linux64"), scenario_arguments(unpacked[v][1]))
            for v in ("2.0", "3.0")}


@pytest.mark.parametrize("version", ["2.0", "3.0"])
def test_win64_under_wine_equals_linux64_to_the_last_bit(windows_masters, wine_env, unpacked, linux_runs, version):
    md = unpacked[version][1]
    windows = run_windows(windows_masters[version], binary(unpacked, version, "win64"),
                          scenario_arguments(md), wine_env)
    series, replayed, ok = parse(windows, md)
    assert ok and replayed == STEPS // 2, "the mid-run FMU state restored and replayed bit-identically"
    assert all(len(s) == STEPS + 1 for s in series.values())
    # Every line: each output at all 2001 communication points as IEEE-754 bits.
    assert windows == linux_runs[version]


def test_the_scenario_has_non_trivial_dynamics_alike_in_both_standards(unpacked, linux_runs):
    two, _, _ = parse(linux_runs["2.0"], unpacked["2.0"][1])
    three, _, _ = parse(linux_runs["3.0"], unpacked["3.0"][1])
    for name in OUTPUTS:
        assert two[name].view(np.uint64).tolist() == three[name].view(np.uint64).tolist(), name
        assert np.all(np.isfinite(two[name])), name
    # The side-slip, the steering and the gear's loads move the aircraft: each recorded
    # state changes at every step (no output is a constant the comparison would hold for
    # free), the yaw rate turns the heading, and the path leaves the runway's axis.
    for name in ("yawRate", "heading", "y", "vLat", "lateralVelocity", "x", "V"):
        assert np.count_nonzero(np.diff(two[name])) == STEPS, name
    assert np.ptp(two["yawRate"]) > 1e-3 and abs(two["heading"][-1]) > 1e-3 and abs(two["y"][-1]) > 1e-2
    # The prescribed acceleration: u = 20 + 0.5 t, to 21 m/s at 2 s.
    assert two["V"][0] == PARAMETERS["taxiSpeed0"]
    assert two["V"][-1] == pytest.approx(21.0, rel=1e-12)
    assert two["steeringAngle"][-1] == INPUTS["steeringCommand"]
