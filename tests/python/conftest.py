"""Shared fixtures: where the FMU and the shimmy binary are, and small FMPy helpers.

Run from the repository root after `cargo run --release -- fmu`:
    .venv/bin/python -m pytest tests/python
Environment: FMU_PATH (default fmu/NoseGearShimmy.fmu), SHIMMY_BIN (default
$CARGO_TARGET_DIR/release/shimmy, else target/release/shimmy).
"""
import os
import shutil
import subprocess
import tempfile
import zipfile

import numpy as np
import pytest
import struct

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def _tyre_codes():
    """Every `tyreModel` code, from the committed model description (the tyre registry's
    rows): the suites parametrized by it cover each tyre model the FMU has."""
    import xml.etree.ElementTree as ET
    root = ET.parse(os.path.join(ROOT, "modelDescription", "modelDescription.xml")).getroot()
    for v in root.iter("ScalarVariable"):
        if v.get("name") == "tyreModel":
            i = v.find("Integer")
            return list(range(int(i.get("min")), int(i.get("max")) + 1))
    raise RuntimeError("no tyreModel in modelDescription/modelDescription.xml")


TYRE_CODES = _tyre_codes()


def fmu_path():
    return os.environ.get("FMU_PATH", os.path.join(ROOT, "fmu", "NoseGearShimmy.fmu"))


def fmu3_path():
    """The FMI 3.0 archive beside the FMI 2.0 one: `shimmy fmu` writes STEM-fmi3.fmu."""
    return fmu_path()[:-len(".fmu")] + "-fmi3.fmu"


def shimmy_bin():
    if "SHIMMY_BIN" in os.environ:
        return os.environ["SHIMMY_BIN"]
    target = os.environ.get("CARGO_TARGET_DIR", os.path.join(ROOT, "target"))
    return os.path.join(target, "release", "shimmy")


# The example aircraft's archives as fmu/build.sh writes them (linux64 and win64 binaries).
AIRCRAFT = {v: os.path.join(ROOT, "fmu", name)
            for v, name in [("2.0", "TaxiingAircraft.fmu"), ("3.0", "TaxiingAircraft-fmi3.fmu")]}


@pytest.fixture(scope="session")
def aircraft():
    """{"2.0": path, "3.0": path} of the example aircraft's archives."""
    for path in AIRCRAFT.values():
        if not os.path.isfile(path):
            pytest.fail(f"{path} not found: build the aircraft's archives with `bash fmu/build.sh`")
    return AIRCRAFT


@pytest.fixture(scope="session")
def fmu():
    path = fmu_path()
    if not os.path.isfile(path):
        pytest.fail(f"{path} not found: run `cargo run --release -- fmu` first")
    return path


@pytest.fixture(scope="session")
def shimmy():
    path = shimmy_bin()
    if not os.path.isfile(path):
        pytest.fail(f"{path} not found: run `cargo build --release` or set SHIMMY_BIN")
    return path


@pytest.fixture(scope="session")
def unzipped(fmu):
    d = tempfile.mkdtemp(prefix="ngs-fmu-")
    with zipfile.ZipFile(fmu) as z:
        z.extractall(d)
    yield d
    shutil.rmtree(d, ignore_errors=True)


@pytest.fixture(scope="session")
def so_path(unzipped):
    return os.path.join(unzipped, "binaries", "linux64", "NoseGearShimmy.so")


@pytest.fixture(scope="session")
def model(fmu):
    from fmpy import read_model_description

    return read_model_description(fmu)


def vrs(model, *names):
    by_name = {v.name: v.valueReference for v in model.modelVariables}
    return [by_name[n] for n in names]


def run_cli(shimmy, args):
    """Runs `shimmy simulate` and returns the CSV as a structured array."""
    with tempfile.TemporaryDirectory() as d:
        csv = os.path.join(d, "out.csv")
        subprocess.run([shimmy, "simulate", *args, "--csv", csv], check=True)
        return np.genfromtxt(csv, delimiter=",", names=True)


class Slave:
    """An FMPy FMU2Slave, instantiated, initialised with the given values."""

    def __init__(self, model, unzipped, name="inst", reals=None, ints=None, start=0.0):
        from fmpy.fmi2 import FMU2Slave

        self.model = model
        self.fmu = FMU2Slave(
            guid=model.guid,
            unzipDirectory=unzipped,
            modelIdentifier=model.coSimulation.modelIdentifier,
            instanceName=name,
        )
        self.fmu.instantiate()
        self.reals = reals or {}
        self.ints = ints or {}
        self.start = start
        self.init()

    def init(self):
        f = self.fmu
        f.setupExperiment(startTime=self.start)
        f.enterInitializationMode()
        for n, v in self.reals.items():
            f.setReal(vrs(self.model, n), [v])
        for n, v in self.ints.items():
            f.setInteger(vrs(self.model, n), [v])
        f.exitInitializationMode()
        self.t = self.start

    def outputs(self):
        names = [v.name for v in self.model.modelVariables if v.causality == "output"]
        return self.fmu.getReal(vrs(self.model, *names))

    def run(self, n, h):
        out = []
        for _ in range(n):
            self.fmu.doStep(currentCommunicationPoint=self.t, communicationStepSize=h)
            self.t += h
            out.append(self.outputs())
        return out

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


def fmpy_headers():
    import fmpy

    headers = os.path.join(os.path.dirname(fmpy.__file__), "c-code")
    assert os.path.isfile(os.path.join(headers, "fmi2Functions.h"))
    return headers


def build_c_master(directory, cc, name="master"):
    """Compiles tests/c/NAME.c (master: FMI 2.0, master3: FMI 3.0) with `cc` (the system
    compiler, or x86_64-w64-mingw32-gcc for Windows) against FMPy's official headers."""
    windows = "mingw" in cc
    exe = os.path.join(str(directory), name + (".exe" if windows else ""))
    src = os.path.join(ROOT, "tests", "c", name + ".c")
    flags = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-I", fmpy_headers()]
    libs = [] if windows else ["-D_POSIX_C_SOURCE=200809L", "-ldl", "-lm"]
    if shutil.which(cc) is None:
        pytest.fail(f"{cc} not found" + (": install Debian's gcc-mingw-w64-x86-64" if windows else ""))
    subprocess.run([cc, *flags, src, "-o", exe, *libs], check=True)
    return exe


def parse_master(stdout):
    """The C master's output: psi per step (from its IEEE-754 bits), refused calls with
    their status and number of logged errors, and the scalar lines."""
    run = {"psi": [], "refused": {}}
    for line in stdout.replace("\r\n", "\n").splitlines():
        words = line.split()
        if not words:
            continue
        if words[0] == "psi":
            run["psi"].append(struct.unpack("<d", bytes.fromhex(words[2])[::-1])[0])
        elif words[0] == "refused" and words[1] != "wrong-guid":
            run["refused"][words[1]] = (int(words[2]), int(words[3]))
        elif words[0] in ("symbols", "replayed", "other_messages", "early_returns"):
            run[words[0]] = int(words[1])
        elif words[0] in ("psi_final", "amplitude"):
            run[words[0]] = float(words[1])
    run["psi"] = np.array(run["psi"])
    run["ok"] = stdout.strip().endswith("OK")
    return run
