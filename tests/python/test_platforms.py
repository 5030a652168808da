"""Each platform the FMU carries, checked and run.

linux64 must load with glibc 2.17 and give the native build's results to the last bit;
win64 must be a PE32+ x86-64 DLL that exports exactly the 34 FMI 2.0 and 75 FMI 3.0 functions, imports only
DLLs that ship with Windows, and, loaded by the same C master through LoadLibrary under
Wine, give the linux64 results to the last bit: through FMI 2.0 (tests/c/master.c) and
through FMI 3.0 (tests/c/master3.c, on the FMI 3.0 archive's x86_64-windows and
x86_64-linux binaries). The headers are read with binutils' objdump, independently of the
project's own reading of them (src/packaging/library.rs).
"""
import os
import re
import shutil
import subprocess
import zipfile

import numpy as np
import pytest
from fmpy import simulate_fmu

from conftest import ROOT, build_c_master, fmpy_headers, fmu3_path, parse_master, TYRE_CODES
from test_binary import FMI2_CS_FUNCTIONS

MAX_GLIBC = (2, 17)
# One library carries both APIs (FMI 2.0 and 3.0, 1.56 MB for win64); a plotting or CLI
# crate linked in by mistake would add several MB.
MAX_BYTES = 2.0e6
# DLLs that are part of Windows itself (system32); nothing of a compiler's runtime
# (libgcc_s_seh-1, libwinpthread-1, libstdc++-6) or of a redistributable MSVC runtime
# (msvcr120, msvcp140, vcruntime140).
WINDOWS_SYSTEM_DLLS = {"kernel32.dll", "ntdll.dll", "advapi32.dll", "msvcrt.dll", "userenv.dll",
                       "ws2_32.dll", "bcrypt.dll", "bcryptprimitives.dll", "user32.dll", "shell32.dll",
                       "ole32.dll", "secur32.dll", "synchronization.dll"}
WINE = os.environ.get("WINE", "/usr/lib/wine/wine64")
MINGW_GCC = "x86_64-w64-mingw32-gcc"
MINGW_OBJDUMP = "x86_64-w64-mingw32-objdump"


@pytest.fixture(scope="session")
def dll_path(unzipped):
    path = os.path.join(unzipped, "binaries", "win64", "NoseGearShimmy.dll")
    if not os.path.isfile(path):
        pytest.fail("the FMU has no binaries/win64: build the full FMU with `bash fmu/build.sh`")
    return path


@pytest.fixture(scope="session")
def native_library():
    """The library cargo builds for this machine (`cargo build --release -p shimmy-fmu`)."""
    target = os.environ.get("CARGO_TARGET_DIR", os.path.join(ROOT, "target"))
    path = os.environ.get("NATIVE_LIBRARY", os.path.join(target, "release", "libshimmy_fmu.so"))
    if not os.path.isfile(path):
        pytest.fail(f"{path} not found: run `cargo build --release -p shimmy-fmu`")
    return path


def objdump(tool, *args):
    if shutil.which(tool) is None:
        pytest.fail(f"{tool} not found (Debian's binutils / binutils-mingw-w64-x86-64)")
    return subprocess.run([tool, *args], check=True, capture_output=True, text=True).stdout


def pe_exports(dll):
    text = objdump(MINGW_OBJDUMP, "-p", dll)
    table = text.split("[Ordinal/Name Pointer] Table", 1)[1]
    names = []
    for line in table.splitlines()[1:]:
        m = re.match(r"\s+\[\s*\d+\]\s+(\S+)$", line)
        if not m:
            break
        names.append(m.group(1))
    return names


def pe_imports(dll):
    return re.findall(r"DLL Name: (\S+)", objdump(MINGW_OBJDUMP, "-p", dll))


# --- linux64 -----------------------------------------------------------------------------

def test_linux64_needs_at_most_glibc_2_17(so_path):
    text = objdump("objdump", "-T", so_path)
    versions = {tuple(int(p) for p in v.split(".")) for v in re.findall(r"\bGLIBC_([0-9.]+)\b", text)}
    assert versions, "no versioned glibc symbol found: not a glibc-linked library?"
    newest = max(versions)
    assert newest <= MAX_GLIBC, f"needs GLIBC_{'.'.join(map(str, newest))}"


def test_linux64_is_small(so_path):
    assert os.path.getsize(so_path) <= MAX_BYTES


@pytest.fixture(scope="module")
def linux_master(tmp_path_factory):
    return build_c_master(tmp_path_factory.mktemp("linux-master"), "cc")


def run_linux_master(master, library, guid, tyre_model):
    out = subprocess.run([master, library, guid, str(tyre_model), "30", "1", "0.001"],
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr
    return out.stdout


@pytest.mark.parametrize("tyre_model", TYRE_CODES)
def test_linux64_equals_the_native_build_in_the_c_master(linux_master, so_path, native_library, model, tyre_model):
    packaged = run_linux_master(linux_master, so_path, model.guid, tyre_model)
    native = run_linux_master(linux_master, native_library, model.guid, tyre_model)
    assert packaged == native
    assert parse_master(packaged)["ok"]


@pytest.mark.parametrize("tyre_model", TYRE_CODES)
def test_linux64_equals_the_native_build_in_fmpy(unzipped, native_library, tmp_path, tyre_model):
    native_dir = tmp_path / "native"
    shutil.copytree(unzipped, native_dir)
    shutil.copy(native_library, native_dir / "binaries" / "linux64" / "NoseGearShimmy.so")
    t = np.array([0.0, 1.0])
    ramp = np.array(list(zip(t, [20.0, 35.0], [9000.0, 9000.0])),
                    dtype=[("time", float), ("V", float), ("Fz", float)])
    runs = [simulate_fmu(str(d), stop_time=1.0, output_interval=2e-3, input=ramp,
                         start_values={"tyreModel": tyre_model}, output=["psi", "y", "Fy", "Mz"])
            for d in (unzipped, str(native_dir))]
    for name in ("psi", "y", "Fy", "Mz"):
        assert np.array_equal(runs[0][name], runs[1][name]), name


# --- win64 -------------------------------------------------------------------------------

def test_win64_is_a_pe32plus_x86_64_dll(dll_path):
    text = objdump(MINGW_OBJDUMP, "-p", dll_path)
    assert "file format pei-x86-64" in text
    assert re.search(r"Magic\s+020b\s+\(PE32\+\)", text)
    characteristics = text.split("Characteristics", 1)[1].split("\n\n", 1)[0]
    assert "DLL" in characteristics


def fmi3_functions():
    """Every function FMPy's fmi3Functions.h names (the standard's list): its macros
    `#define fmi3X fmi3FullName(fmi3X)`."""
    with open(os.path.join(fmpy_headers(), "fmi3Functions.h")) as f:
        return sorted(set(re.findall(r"#define (fmi3\w+)\s+fmi3FullName\(", f.read())))


def test_win64_exports_exactly_the_fmi2_and_fmi3_functions(dll_path):
    exports = pe_exports(dll_path)
    fmi3 = fmi3_functions()
    assert len(fmi3) == 75
    assert sorted(exports) == sorted(FMI2_CS_FUNCTIONS + fmi3)


def test_win64_imports_only_windows_system_dlls(dll_path):
    imports = {d.lower() for d in pe_imports(dll_path)}
    assert "kernel32.dll" in imports
    assert imports <= WINDOWS_SYSTEM_DLLS, f"not part of Windows: {sorted(imports - WINDOWS_SYSTEM_DLLS)}"


def test_win64_is_small(dll_path):
    assert os.path.getsize(dll_path) <= MAX_BYTES


@pytest.fixture(scope="module")
def windows_master(tmp_path_factory):
    return build_c_master(tmp_path_factory.mktemp("windows-master"), MINGW_GCC)


@pytest.fixture(scope="module")
def wine_env(tmp_path_factory):
    if not os.access(WINE, os.X_OK):
        pytest.fail(f"{WINE} not found: install Debian's wine64 (apt-get install wine64 wine)")
    env = dict(os.environ, WINEPREFIX=str(tmp_path_factory.mktemp("wineprefix")), WINEDEBUG="-all")
    return env


def run_windows_master(master, dll, guid, tyre_model, env):
    # The DLL under its FMI name, beside the master, as an importer unpacks it.
    here = os.path.dirname(master)
    shutil.copy(dll, os.path.join(here, "NoseGearShimmy.dll"))
    out = subprocess.run([WINE, master, "NoseGearShimmy.dll", guid, str(tyre_model), "30", "1", "0.001"],
                         capture_output=True, text=True, cwd=here, env=env, timeout=300)
    assert out.returncode == 0, out.stdout + out.stderr
    return out.stdout.replace("\r\n", "\n"), out.stderr.replace("\r\n", "\n")


@pytest.mark.parametrize("tyre_model", TYRE_CODES)
def test_win64_under_wine_equals_linux64_to_the_last_bit(windows_master, linux_master, wine_env, dll_path,
                                                         so_path, model, tyre_model):
    windows, log = run_windows_master(windows_master, dll_path, model.guid, tyre_model, wine_env)
    linux = run_linux_master(linux_master, so_path, model.guid, tyre_model)
    run = parse_master(windows)
    assert run["ok"] and run["symbols"] == 34 and len(run["psi"]) == 1000
    assert run["replayed"] == 500, "the mid-run FMU state restored and replayed bit-identically"
    for what, (status, logged) in run["refused"].items():
        assert status == 3 and logged >= 1, f"{what}: status {status}, {logged} errors logged"
    assert len(run["refused"]) == 5
    assert "unknown value reference 4242" in log and "is NULL" in log and "NaN" in log
    # Every line — psi at all 1000 steps as IEEE-754 bits, the refusals, the amplitude.
    assert windows == linux


# --- FMI 3.0: the same, through the FMI 3.0 archive ------------------------------------------

@pytest.fixture(scope="module")
def fmi3_archive(tmp_path_factory):
    """The FMI 3.0 archive beside the FMI 2.0 one (`shimmy fmu` writes STEM-fmi3.fmu),
    unpacked, and its instantiation token."""
    from fmpy import read_model_description
    path = fmu3_path()
    if not os.path.isfile(path):
        pytest.fail(f"{path} not found: build both FMUs with `bash fmu/build.sh`")
    d = tmp_path_factory.mktemp("fmi3")
    with zipfile.ZipFile(path) as z:
        z.extractall(d)
    return d, read_model_description(path).guid


@pytest.fixture(scope="module")
def masters3(tmp_path_factory):
    return (build_c_master(tmp_path_factory.mktemp("linux-master3"), "cc", "master3"),
            build_c_master(tmp_path_factory.mktemp("windows-master3"), MINGW_GCC, "master3"))


@pytest.mark.parametrize("tyre_model", TYRE_CODES)
def test_win64_under_wine_equals_linux64_to_the_last_bit_through_fmi3(masters3, fmi3_archive, wine_env,
                                                                      linux_master, so_path, model, tyre_model):
    unpacked, token = fmi3_archive
    linux_master3, windows_master3 = masters3
    dll = unpacked / "binaries" / "x86_64-windows" / "NoseGearShimmy.dll"
    so = unpacked / "binaries" / "x86_64-linux" / "NoseGearShimmy.so"
    windows, log = run_windows_master(windows_master3, str(dll), token, tyre_model, wine_env)
    out = subprocess.run([linux_master3, str(so), token, str(tyre_model), "30", "1", "0.001"],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stdout + out.stderr
    linux = out.stdout
    run = parse_master(windows)
    assert run["ok"] and run["symbols"] == 75 and len(run["psi"]) == 1000
    assert run["replayed"] == 500, "the mid-run FMU state restored and replayed bit-identically"
    assert run["early_returns"] >= 2, "a step past the work ceiling returned early (the DLL too)"
    assert run["refused"] and all(status == 3 and logged == 1 for status, logged in run["refused"].values())
    # The messages of the refusals, not only their count, are the Linux build's (the
    # logger's lines, "STATUS CATEGORY: MESSAGE"; Wine adds notes of its own).
    def logged(text):
        return [line for line in text.splitlines() if re.match(r"\d logStatus", line)]
    assert logged(log) == logged(out.stderr) and len(logged(log)) >= len(run["refused"])
    # Every line: psi at all 1000 steps as IEEE-754 bits, the refusals, the amplitude.
    assert windows == linux
    # And FMI 3.0 on Windows gives FMI 2.0's numbers on Linux.
    fmi2 = parse_master(run_linux_master(linux_master, so_path, model.guid, tyre_model))
    assert np.array_equal(run["psi"].view(np.uint64), fmi2["psi"].view(np.uint64))


# --- packaging refuses what a platform cannot load -----------------------------------------

@pytest.mark.parametrize("platform,which", [("win64", "so"), ("linux64", "dll")])
def test_shimmy_fmu_refuses_the_other_platforms_binary(shimmy, so_path, dll_path, tmp_path, platform, which):
    path = so_path if which == "so" else dll_path
    out = tmp_path / "x.fmu"
    r = subprocess.run([shimmy, "fmu", "--out", str(out), "--no-check", "--binary", f"{platform}={path}"],
                       capture_output=True, text=True)
    assert r.returncode != 0
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and path in lines[0] and f"not a {platform} library" in lines[0], r.stderr
    assert list(tmp_path.iterdir()) == []


def test_a_missing_cross_toolchain_is_named_in_one_line(tmp_path):
    empty = tmp_path / "empty"
    empty.mkdir()
    env = dict(os.environ, SHIMMY_DEBIAN_BIN=str(empty), SHIMMY_DEBIAN_RUST_SRC=str(empty))
    r = subprocess.run(["bash", os.path.join(ROOT, "fmu", "build.sh"), "--no-install", "--out", str(tmp_path / "x.fmu")],
                       capture_output=True, text=True, env=env)
    assert r.returncode != 0
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    for package in ("gcc-mingw-w64-x86-64", "rustc-web", "cargo-web", "rust-web-src"):
        assert package in lines[0]
    assert not (tmp_path / "x.fmu").exists()


def test_the_documentation_names_each_platform_and_its_requirement(fmu):
    with zipfile.ZipFile(fmu) as z:
        html = z.read("documentation/index.html").decode()
    assert "binaries/linux64/NoseGearShimmy.so" in html and "glibc 2." in html
    assert "binaries/win64/NoseGearShimmy.dll" in html and "Windows 7 or later" in html
    assert "Wine" in html
