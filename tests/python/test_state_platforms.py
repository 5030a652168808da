"""FMU states that move between platforms.

A state serialized by the linux64 library is restored by the win64 DLL under Wine, and
the other way round, and the continued run equals an uninterrupted one to the last bit:
every output after every step, for every tyre model, through FMI 2.0
(fmi2SerializeFMUstate / fmi2DeSerializeFMUstate) and FMI 3.0 (fmi3SerializeFMUState /
fmi3DeserializeFMUState). The runs are made by the C masters tests/c/state_master.c and
state_master3.c (usage in tests/c/state_master.h), built for Linux with the system
compiler and for Windows with mingw-w64, which write the state to a file as raw bytes
and continue from such a file in a second, differently initialised instance.

The format's byte order is little-endian on both platforms (the header checked here;
docs/fmu.md, "Saved FMU states"), and a state whose version field names an older format is
refused on both, with a message naming both versions.
"""
import os
import re
import shutil
import struct
import subprocess
import zipfile

import pytest

from conftest import ROOT, build_c_master, fmu3_path, TYRE_CODES

WINE = os.environ.get("WINE", "/usr/lib/wine/wine64")
MINGW_GCC = "x86_64-w64-mingw32-gcc"
HEADER = 24
FMI3_TAG = 0x0300_0000
# A run with shimmy fully developed (ψ swings by ±0.44 to ±0.61 rad at 30 m/s), the
# state taken in the middle of it: 1000 steps of 1 ms, the state after step 400.
SPEED, STEP, STEPS, K = 30.0, 1e-3, 1000, 400


def bits(x):
    return struct.pack(">d", x).hex()


@pytest.fixture(scope="module")
def wine_env(tmp_path_factory):
    if not os.access(WINE, os.X_OK):
        pytest.fail(f"{WINE} not found: install Debian's wine64 (apt-get install wine64 wine)")
    env = dict(os.environ, WINEPREFIX=str(tmp_path_factory.mktemp("wineprefix")), WINEDEBUG="-all")
    # One Wine server for the module's runs (otherwise each run may wait for one to stop
    # or start); it serves this prefix only and is stopped with it.
    server = os.path.join(os.path.dirname(WINE), "wineserver")
    persistent = os.access(server, os.X_OK)
    if persistent:
        subprocess.run([server, "-p"], env=env, check=True, timeout=60)
    yield env
    if persistent:
        subprocess.run([server, "-k"], env=env, timeout=60)
        subprocess.run([server, "-w"], env=env, timeout=60)


@pytest.fixture(scope="module")
def sides(tmp_path_factory, unzipped, model):
    """Per standard: a directory per platform holding its master and its library (the
    DLL beside the master, under its FMI name, as an importer unpacks it), the token, and
    the outputs (name, value reference) of the model description."""
    from fmpy import read_model_description
    path3 = fmu3_path()
    if not os.path.isfile(path3):
        pytest.fail(f"{path3} not found: build both FMUs with `bash fmu/build.sh`")
    unzipped3 = tmp_path_factory.mktemp("fmi3-archive")
    with zipfile.ZipFile(path3) as z:
        z.extractall(unzipped3)
    model3 = read_model_description(path3)
    layout = {"2.0": ("state_master", unzipped, "linux64", "win64", model),
              "3.0": ("state_master3", str(unzipped3), "x86_64-linux", "x86_64-windows", model3)}
    out = {}
    for api, (master, root, linux, windows, md) in layout.items():
        so = os.path.join(root, "binaries", linux, "NoseGearShimmy.so")
        dll = os.path.join(root, "binaries", windows, "NoseGearShimmy.dll")
        for f in (so, dll):
            if not os.path.isfile(f):
                pytest.fail(f"{f} not found: build the full FMUs with `bash fmu/build.sh`")
        lin = tmp_path_factory.mktemp(f"linux-{master}")
        win = tmp_path_factory.mktemp(f"windows-{master}")
        shutil.copy(dll, win / "NoseGearShimmy.dll")
        outputs = [(v.name, v.valueReference) for v in md.modelVariables if v.causality == "output"]
        out[api] = {"linux": (build_c_master(lin, "cc", master), so, lin),
                    "windows": (build_c_master(win, MINGW_GCC, master), "NoseGearShimmy.dll", win),
                    "token": md.guid, "outputs": outputs}
    return out


def run(side, platform, tyre, save="-", restore="-", env=None, expect=0):
    """One master run in the platform's directory (state files by name, relative to
    it). Returns {"run": {(name, j): bits}, "restored": {...}, "saved": (k, size)}, the
    stdout lines and stderr."""
    master, library, cwd = side[platform]
    args = [master, library, side["token"], str(tyre), bits(SPEED), str(STEPS), bits(STEP), str(K),
            save, restore] + [f"{n}={vr}" for n, vr in side["outputs"]]
    if platform == "windows":
        args = [WINE] + args
    # Into files, not pipes: Wine's helper processes inherit the handles and would hold
    # a pipe open for seconds after the master has exited.
    with open(cwd / "stdout.txt", "w+b") as out, open(cwd / "stderr.txt", "w+b") as err:
        p = subprocess.run(args, stdout=out, stderr=err, cwd=cwd, env=env, timeout=300)
        out.seek(0)
        err.seek(0)
        stdout, stderr = (f.read().decode().replace("\r\n", "\n") for f in (out, err))
    assert p.returncode == expect, stdout[-2000:] + stderr
    result = {"run": {}, "restored": {}, "lines": stdout.splitlines(), "stderr": stderr}
    for line in result["lines"]:
        words = line.split()
        if words[0] in ("run", "restored"):
            result[words[0]][(words[1], int(words[2]))] = words[3]
        elif words[0] == "saved":
            result["saved"] = (int(words[1]), int(words[2]))
    if expect == 0:
        assert result["lines"][-1] == "OK"
    return result


def check_header(state, api):
    """Magic, version, length and checksum fields, each read as little-endian."""
    version = struct.unpack("<I", state[4:8])[0]
    assert state[:4] == b"NGS1"
    assert version & FMI3_TAG == (FMI3_TAG if api == "3.0" else 0)
    assert struct.unpack("<Q", state[8:16])[0] == len(state) - HEADER
    assert struct.unpack("<Q", state[16:24])[0] == fnv1a64(state[HEADER:])
    return version & ~FMI3_TAG


def fnv1a64(data):
    h = 0xcbf29ce484222325
    for b in data:
        h = ((h ^ b) * 0x100000001b3) & 0xFFFFFFFFFFFFFFFF
    return h


def state_version():
    """STATE_VERSION of crates/fmu/src/gear.rs, the gear's payload version."""
    with open(os.path.join(ROOT, "crates", "fmu", "src", "gear.rs")) as f:
        return int(re.search(r"pub const STATE_VERSION: u32 = (\d+);", f.read()).group(1))


@pytest.mark.parametrize("tyre", TYRE_CODES)
@pytest.mark.parametrize("api", ["2.0", "3.0"])
def test_a_state_moves_between_linux64_and_win64_bit_identically(sides, wine_env, api, tyre):
    side = sides[api]
    names = [n for n, _ in side["outputs"]]
    lin_dir, win_dir = side["linux"][2], side["windows"][2]
    # linux64: the uninterrupted run, and its state after step K to a file.
    linux = run(side, "linux", tyre, save="linux.state")
    assert linux["saved"][0] == K and len(linux["run"]) == len(names) * STEPS
    shutil.copy(lin_dir / "linux.state", win_dir / "linux.state")
    # win64 under Wine: the same run and its state; then, in a second instance, the
    # linux64 state restored and continued.
    windows = run(side, "windows", tyre, save="windows.state", restore="linux.state", env=wine_env)
    shutil.copy(win_dir / "windows.state", lin_dir / "windows.state")
    # linux64: the win64 state restored and continued.
    back = run(side, "linux", tyre, restore="windows.state")

    uninterrupted = linux["run"]
    # The restored instance gives, right after fmi2SetFMUstate / fmi3SetFMUState, the
    # outputs of step K, and after each later step those of the uninterrupted run.
    expected = {(n, j): uninterrupted[(n, j)] for n in names for j in range(K, STEPS + 1)}
    assert len(expected) == len(names) * (STEPS - K + 1)
    assert windows["run"] == uninterrupted, "win64's own run differs from linux64's"
    assert windows["restored"] == expected, "linux64 state -> win64 differs"
    assert back["restored"] == expected, "win64 state -> linux64 differs"

    state = (lin_dir / "linux.state").read_bytes()
    assert (win_dir / "windows.state").read_bytes() == state, "the two platforms serialize differently"
    assert len(state) == linux["saved"][1] == windows["saved"][1]
    assert check_header(state, api) == state_version()
    psi = [struct.unpack(">d", bytes.fromhex(uninterrupted[("psi", j)]))[0] for j in range(K, STEPS + 1)]
    assert max(psi) - min(psi) > 0.5, "no shimmy: the continuation would prove little"


@pytest.mark.parametrize("api", ["2.0", "3.0"])
def test_the_von_schlippe_state_carries_its_delay_history(sides, api):
    """The states of the scenario above, by size: von Schlippe's is the others' plus its
    delay history (8-coefficient segments of f64), which moved between the platforms too."""
    side = sides[api]
    sizes = {}
    for tyre in TYRE_CODES:
        sizes[tyre] = run(side, "linux", tyre, save="size.state")["saved"][1]
    others = {sizes[t] for t in TYRE_CODES if t != 2}
    assert len(others) == 1 and sizes[2] >= max(others) + 10 * 8 * 8, sizes


@pytest.mark.parametrize("platform", ["linux", "windows"])
@pytest.mark.parametrize("api", ["2.0", "3.0"])
def test_a_state_of_an_older_format_version_is_refused_naming_both_versions(sides, wine_env, api, platform):
    side = sides[api]
    cwd = side[platform][2]
    run(side, platform, 2, save="current.state", env=wine_env)
    state = bytearray((cwd / "current.state").read_bytes())
    version = check_header(state, api)
    older = version - 1
    state[4:8] = struct.pack("<I", older | (FMI3_TAG if api == "3.0" else 0))
    (cwd / "older.state").write_bytes(bytes(state))
    refused = run(side, platform, 2, restore="older.state", env=wine_env, expect=2)
    assert refused["lines"] == ["refused deserialize 3 1"], "fmiError, one message, no state"
    message = f"format version {older} is not supported (this build reads {version};"
    assert message in refused["stderr"], refused["stderr"]


@pytest.mark.parametrize("platform", ["linux", "windows"])
@pytest.mark.parametrize("api,other", [("2.0", "3.0"), ("3.0", "2.0")])
def test_a_state_of_the_other_standards_instance_is_refused_by_name(sides, wine_env, api, other, platform):
    # The state saved through OTHER by linux64 (win64 writes the same bytes, as shown above).
    saver = sides[other]
    run(saver, "linux", 2, save="for-the-other.state")
    cwd = sides[api][platform][2]
    shutil.copy(saver["linux"][2] / "for-the-other.state", cwd / "from-the-other.state")
    refused = run(sides[api], platform, 2, restore="from-the-other.state", env=wine_env, expect=2)
    assert refused["lines"] == ["refused deserialize 3 1"]
    message = f"a state of an FMI {other} instance of this FMU; an FMI {api} instance cannot restore it"
    assert message in refused["stderr"], refused["stderr"]
