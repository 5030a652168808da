"""The whole-aircraft taxi co-simulation as an SSP 1.0 package (examples/taxi/) in three
masters: FMPy's SSP runner, the Open Simulation Platform's libcosim (libcosimpy) and
ecos (ecospy). The scenario is the package's parameter set "taxi": the aircraft starts at
15 m/s and accelerates at 1 m/s^2 (`acceleration`, an input the parameter set gives a
start value), the gear starts from a yaw of 0.5 degree, Somieski tyre; 6 s. The shimmy
onset on this aircraft is at 18.58 m/s (`shimmy hopf --on-aircraft`), so the oscillation
decays until about 3.6 s and grows after.

What each master does with the package, learnt from their sources and checked here to
the last bit against a hand-coded FMPy loop (`jacobi`), is in examples/taxi/README.md.
All three are Jacobi schemes (every FMU steps on the inputs of the last communication
point); they differ in the clock (FMPy and ecos add h to a double, libcosim counts
integer nanoseconds) and in the inputs of the first step (libcosim and ecos propagate the
initial outputs, FMPy's runner starts every connector at 0).

`run(ssp, master, step)` (or the `runs` fixture: `runs(master, step)`) returns the gear's
psi, the aircraft's yawRate, y and V with the master's time, at every communication
point or sampled every `every` seconds (10 ms by default: t = 0.01, 0.02, ..., 6.0; no
t = 0 row, which FMPy's runner does not record), for comparing steps, masters and the
monolithic reference, `shimmy simulate --on-aircraft` (gear and aircraft integrated as
one system), which every master converges to at first order.

`SHIMMY_SSP_BENCH=1` also runs the 60 s libcosim timing (skipped otherwise)."""
import functools
import os
import subprocess
import time
import types
import xml.etree.ElementTree as ET
import zipfile

import fmpy
import numpy as np
import pytest
from fmpy.fmi2 import FMU2Slave

from conftest import ROOT, fmu3_path

from ecospy import EcosLib, EcosSimulation
from libcosimpy.CosimEnums import CosimVariableType
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimObserver import CosimObserver

# Both log every FMU's life at info/debug level.
log_output_level(CosimLogLevel.WARNING)
EcosLib.set_log_level("warn")

EXAMPLE = os.path.join(ROOT, "examples", "taxi")

STOP = 6.0
STEPS = (0.001, 0.002, 0.005, 0.01)
SAMPLE = 0.01
MASTERS = ("fmpy", "libcosim", "ecos")
PARAMETER_SET = "taxi"
# What is recorded: (component, variable) under the name `run` returns it.
RECORDED = {"psi": ("gear", "psi"), "yawRate": ("aircraft", "yawRate"),
            "y": ("aircraft", "y"), "V": ("aircraft", "V")}
COMPARED = ("psi", "yawRate", "y")
TO_GEAR = ("V", "vLat", "yawRate", "Fz", "steeringAngle")
TO_AIRCRAFT = ("FyAirframe", "MzAirframe")
# The scenario (examples/taxi/*.ssv); the test checks the package says the same.
SPEED0, ACCELERATION, PSI0 = 15.0, 1.0, np.radians(0.5)
ONSET_SPEED = 18.58  # m/s, `shimmy hopf --on-aircraft` (Somieski, the aircraft's nose load)


def _make_ssp_module():
    """examples/taxi/make_ssp.py, loaded without writing a __pycache__ into examples/."""
    path = os.path.join(EXAMPLE, "make_ssp.py")
    module = types.ModuleType("make_ssp")
    module.__file__ = path
    with open(path) as f:
        exec(compile(f.read(), path, "exec"), module.__dict__)
    return module


make_ssp = _make_ssp_module().make_ssp


def alone(path, seconds=1.0):
    """The aircraft FMU alone in FMPy, from the scenario's speed and acceleration."""
    return fmpy.simulate_fmu(path, stop_time=seconds, output_interval=0.01,
                             start_values={"taxiSpeed0": SPEED0, "acceleration": ACCELERATION},
                             output=["V", "yawRate", "y"])


@functools.lru_cache(maxsize=None)
def _refuses_acceleration(path):
    try:
        alone(path, seconds=0.1)
    except Exception as e:
        return str(e)
    return None


@pytest.fixture(scope="module")
def aircraft(aircraft):
    """The aircraft's archives (conftest), checked to take the scenario's `acceleration`:
    an archive whose library refuses it makes libcosim abort the Python process (not a
    test failure) in the runs below."""
    for path in aircraft.values():
        refused = _refuses_acceleration(path)
        if refused:
            pytest.fail(f"{path} refuses the input `acceleration` ({refused}): its library "
                        "does not take the value reference its model description gives (a stale "
                        "build, or the FMU's variable table out of value-reference order)")
    return aircraft


@pytest.fixture(scope="module")
def ssp(tmp_path_factory, fmu, aircraft):
    """The taxi SSP with the FMI 2.0 archives of both FMUs."""
    return make_ssp(str(tmp_path_factory.mktemp("ssp") / "taxi.ssp"), fmu, aircraft["2.0"])


@pytest.fixture(scope="module")
def ssp3(tmp_path_factory, aircraft):
    """The same package with the FMI 3.0 archives (only ecos reads it: see README.md)."""
    if not os.path.isfile(fmu3_path()):
        pytest.fail(f"{fmu3_path()} not found: build both FMUs with `bash fmu/build.sh`")
    return make_ssp(str(tmp_path_factory.mktemp("ssp3") / "taxi-fmi3.ssp"), fmu3_path(),
                    aircraft["3.0"])


@pytest.fixture(scope="module")
def runs(ssp):
    """`runs(master, step, every=SAMPLE)`: `run` on the FMI 2.0 package."""
    return functools.partial(run, ssp)


# --- the masters -------------------------------------------------------------------------

def parameter_set(ssp_path):
    """The package's parameter values as {component: [(name, type, value)]}, read by FMPy's
    SSD reader (which validates the .ssd and each .ssv against the SSP 1.0 schemas)."""
    from fmpy.ssp.ssd import read_ssd
    out = {}
    for component in read_ssd(ssp_path).system.elements:
        out[component.name] = [(p.name, p.type, p.value)
                               for binding in component.parameterBindings
                               for values in binding.parameterValues for p in values.parameters]
    return out


def _fmpy(ssp_path, h, n):
    """FMPy's SSP runner. It does not apply the .ssd's parameter bindings itself: it takes
    one parameter set with hierarchical names (component.variable), set before
    initialisation. Its loop `while time < stop_time` runs on a clock that adds h, which
    can fall short of 6 s after n steps and take one more: the stop time is T - h/2. It
    records each step's outputs under the time the step started."""
    from fmpy.ssp.simulation import simulate_ssp
    from fmpy.ssp.ssd import Parameter, ParameterSet
    hierarchical = ParameterSet(name=PARAMETER_SET)
    for component, parameters in parameter_set(ssp_path).items():
        hierarchical.parameters += [Parameter(name=f"{component}.{name}", type=kind, value=value)
                                    for name, kind, value in parameters]
    rows = simulate_ssp(ssp_path, start_time=0.0, stop_time=STOP - h / 2, step_size=h,
                        parameter_set=hierarchical)
    return rows["time"] + h, {k: rows[f"{c}.{v}"] for k, (c, v) in RECORDED.items()}


def _libcosim(ssp_path, h, n):
    """libcosim from the .ssp archive, its fixed-step algorithm at `h` (integer ns), the
    component bindings applied as its default parameter set; a time-series observer."""
    ns = int(round(h * 1e9))
    execution = CosimExecution.from_ssp_file(ssp_path, step_size=ns)
    index = {s.name.decode(): s.index for s in execution.slave_infos()}
    refs = {(c, v.name.decode()): v.reference for c in index
            for v in execution.slave_variables(index[c])}
    observer = CosimObserver.create_time_series(buffer_size=n + 1)
    assert execution.add_observer(observer)
    for c, v in RECORDED.values():
        assert observer.start_time_series(index[c], refs[c, v], CosimVariableType.REAL)
    assert execution.step(n)
    assert execution.status().current_time == n * ns
    out, times = {}, None
    for k, (c, v) in RECORDED.items():
        tp, steps, values = observer.time_series_real_samples(index[c], refs[c, v], from_step=1,
                                                              sample_count=n)
        assert list(steps) == list(range(1, n + 1))
        out[k] = np.array(values)
        times = np.array(tp) / 1e9
    return times, out


def _ecos(ssp_path, h, n):
    """ecos from the .ssp archive at `h`, the parameter set applied by its name (ecos
    applies none unless init() names one)."""
    times, out = np.empty(n), {k: np.empty(n) for k in RECORDED}
    names = {k: f"{c}::{v}" for k, (c, v) in RECORDED.items()}
    with EcosSimulation(ssp_path=ssp_path, step_size=h) as sim:
        assert sim.init(start_time=0.0, parameter_set=PARAMETER_SET)
        for i in range(n):
            times[i] = sim.step()
            for k, name in names.items():
                out[k][i] = sim.get_real(name)
        sim.terminate()
    return times, out


DRIVERS = {"fmpy": _fmpy, "libcosim": _libcosim, "ecos": _ecos}


@functools.lru_cache(maxsize=None)
def _run(ssp_path, master, h):
    n = int(round(STOP / h))
    times, values = DRIVERS[master](ssp_path, h, n)
    return dict(time=np.asarray(times, dtype=float), **values)


def run(ssp_path, master, step, every=SAMPLE):
    """The taxi run of the package `ssp_path` in `master` ("fmpy", "libcosim", "ecos") at
    communication step `step` (s): {"time", "psi", "yawRate", "y", "V"}, numpy arrays of
    the values after each communication point t_k = k step (k = 1..n, the master's own
    clock), sampled every `every` seconds (a multiple of `step`; None: every point).
    Cached: the arrays are shared, do not modify them."""
    full = _run(ssp_path, master, step)
    if every is None:
        return full
    m = int(round(every / step))
    assert abs(m * step - every) < 1e-12, (every, step)
    return {k: v[m - 1::m] for k, v in full.items()}


# --- a hand-coded Jacobi loop, each master's semantics ------------------------------------

@pytest.fixture(scope="module")
def unpacked(ssp, tmp_path_factory):
    """The package's FMUs unpacked for FMPy's FMU2Slave, with their model descriptions."""
    d = tmp_path_factory.mktemp("unpacked")
    with zipfile.ZipFile(ssp) as z:
        z.extractall(d)
    out = {}
    for name in ("aircraft", "gear"):
        path = os.path.join(d, "resources", name + ".fmu")
        out[name] = (fmpy.extract(path, unzipdir=str(d / name)), fmpy.read_model_description(path))
    return out


def jacobi(unpacked, values, h, clock, first_inputs):
    """The two FMUs stepped by hand as a Jacobi scheme: both step from the same
    communication point on the inputs taken after the previous one. `clock`: "sum"
    (t_(k+1) = t_k + h in double, doStep(t_k, h): FMPy, ecos) or "ns" (t_k = k h_ns / 1e9,
    doStep(t_k, t_(k+1) - t_k): libcosim). `first_inputs`: "propagated" (the inputs of the
    first step are the other FMU's outputs after initialisation, propagated through
    initialisation mode twice: libcosim, ecos) or "zero" (FMPy). The parameter values are
    set in initialisation mode."""
    slaves, refs = {}, {}
    for name, (directory, md) in unpacked.items():
        s = FMU2Slave(guid=md.guid, unzipDirectory=directory,
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        s.instantiate()
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        refs[name] = {v.name: v.valueReference for v in md.modelVariables}
        for p, kind, value in values[name]:
            if kind == "Real":
                s.setReal([refs[name][p]], [float(value)])
            else:
                s.setInteger([refs[name][p]], [int(value)])
        slaves[name] = s
    plane, gear = slaves["aircraft"], slaves["gear"]
    av, gv = refs["aircraft"], refs["gear"]
    to_gear = lambda: plane.getReal([av[x] for x in TO_GEAR])
    to_plane = lambda: gear.getReal([gv[x] for x in TO_AIRCRAFT])
    if first_inputs == "propagated":
        for _ in range(2):
            gear.setReal([gv[x] for x in TO_GEAR], to_gear())
            plane.setReal([av[x] for x in TO_AIRCRAFT], to_plane())
    for s in slaves.values():
        s.exitInitializationMode()
    if first_inputs == "propagated":
        u_gear, u_plane = to_gear(), to_plane()
    else:
        u_gear, u_plane = [0.0] * len(TO_GEAR), [0.0] * len(TO_AIRCRAFT)
    n, ns = int(round(STOP / h)), int(round(h * 1e9))
    out = {k: np.empty(n) for k in ("time", *RECORDED)}
    t = 0.0
    for k in range(n):
        if clock == "ns":
            t0, t1 = (k * ns) / 1e9, ((k + 1) * ns) / 1e9
            tk, dt = t0, t1 - t0
        else:
            tk, dt, t1 = t, h, t + h
        gear.setReal([gv[x] for x in TO_GEAR], u_gear)
        plane.setReal([av[x] for x in TO_AIRCRAFT], u_plane)
        plane.doStep(currentCommunicationPoint=tk, communicationStepSize=dt)
        gear.doStep(currentCommunicationPoint=tk, communicationStepSize=dt)
        u_gear, u_plane = to_gear(), to_plane()
        t = t1
        out["time"][k] = t1
        for name, (c, v) in RECORDED.items():
            out[name][k] = slaves[c].getReal([refs[c][v]])[0]
    for s in slaves.values():
        s.terminate()
        s.freeInstance()
    return out


SEMANTICS = {"fmpy": ("sum", "zero"), "libcosim": ("ns", "propagated"),
             "ecos": ("sum", "propagated")}


# --- helpers for the checks --------------------------------------------------------------

def envelope(r, window=0.25):
    """max |psi| over consecutive windows of `window` s of a full-grid run, with the
    windows' mid times."""
    t, psi = r["time"], r["psi"]
    edges = np.arange(0.0, STOP + 1e-9, window)
    amp = np.array([np.abs(psi[(t > a) & (t <= b)]).max() for a, b in zip(edges[:-1], edges[1:])])
    return 0.5 * (edges[:-1] + edges[1:]), amp


def max_differences(a, b):
    return {k: float(np.abs(a[k] - b[k]).max()) for k in COMPARED}


def bits(x):
    return np.ascontiguousarray(x, dtype=np.float64).view(np.uint64)


# --- the package -------------------------------------------------------------------------

@pytest.mark.parametrize("version", ["2.0", "3.0"])
def test_the_aircraft_takes_its_acceleration_input(aircraft, version):
    """The scenario's acceleration reaches the aircraft FMU: alone, from 15 m/s at 1 m/s^2
    for 1 s it is at 16 m/s, and without the gear's loads it does not yaw at all (so a
    yaw rate in the co-simulation is the gear's)."""
    r = alone(aircraft[version])
    assert r["V"][-1] == pytest.approx(SPEED0 + ACCELERATION * 1.0, abs=1e-9)
    assert np.all(r["yawRate"] == 0.0) and np.all(r["y"] == 0.0)


def test_the_package_is_ssp_1_0_with_the_terminals_connections_and_the_scenario(ssp, aircraft):
    """FMPy's reader validates the .ssd and each .ssv against the SSP 1.0 schemas; the
    connections are the members of the FMI 3.0 terminal "airframe" the two FMUs share
    (same names, opposite causalities), and the parameter set is the scenario."""
    from fmpy.ssp.ssd import read_ssd
    system = read_ssd(ssp).system
    pairs = {((c.startElement, c.startConnector), (c.endElement, c.endConnector))
             for c in system.connections}

    def terminal(path):
        with zipfile.ZipFile(path) as z:
            root = ET.fromstring(z.read("terminalsAndIcons/terminalsAndIcons.xml"))
        t = next(t for t in root.iter("Terminal") if t.get("name") == "airframe")
        return [m.get("variableName") for m in t.iter("TerminalMemberVariable")]

    # The gear's terminal also has steeringTorque (left at 0) and FxAirframe (the
    # aircraft's speed is prescribed): the connections are the members both have.
    members = terminal(aircraft["3.0"])
    assert set(members) < set(terminal(fmu3_path()))
    md = fmpy.read_model_description(aircraft["2.0"])
    causality = {v.name: v.causality for v in md.modelVariables}
    expected = {(("aircraft", m), ("gear", m)) if causality[m] == "output"
                else (("gear", m), ("aircraft", m)) for m in members}
    assert pairs == expected
    values = {(c, n): float(v) for c, ps in parameter_set(ssp).items() for n, _, v in ps}
    assert values == {("aircraft", "taxiSpeed0"): SPEED0,
                      ("aircraft", "acceleration"): ACCELERATION,
                      ("gear", "psi0"): PSI0, ("gear", "tyreModel"): 1.0}
    # acceleration is set by the parameter set only: an input connector for it would be
    # driven (FMPy: by another connection's source) or left to the master.
    assert "acceleration" not in {c.name for e in system.elements for c in e.connectors}


# --- every master ------------------------------------------------------------------------

@pytest.mark.parametrize("step", STEPS)
@pytest.mark.parametrize("master", MASTERS)
def test_the_master_runs_the_whole_stop_time_with_the_parameter_set(runs, master, step):
    r = runs(master, step, every=None)
    n = int(round(STOP / step))
    k = np.arange(1, n + 1)
    assert all(len(v) == n for v in r.values())
    # Its clock on the communication grid, to the rounding of a sum of n steps.
    assert np.abs(r["time"] - k * step).max() < 1e-9
    assert r["time"][-1] == pytest.approx(STOP, abs=1e-9)
    # taxiSpeed0 and the input acceleration from the parameter set: V = 15 + t.
    assert np.abs(r["V"] - (SPEED0 + ACCELERATION * r["time"])).max() < 1e-9
    # psi0 from it (the default is 1 degree): the first 50 ms swing about 0.5 degree.
    first = np.abs(r["psi"][r["time"] <= 0.05]).max()
    assert 0.8 * PSI0 < first <= PSI0 * (1 + 1e-12)
    s = runs(master, step)
    assert len(s["time"]) == int(round(STOP / SAMPLE))
    assert np.abs(s["time"] - SAMPLE * np.arange(1, len(s["time"]) + 1)).max() < 1e-9


@pytest.mark.parametrize("master", MASTERS)
def test_the_connections_act_both_ways(runs, master):
    """Without the gear's loads the aircraft's yaw rate stays exactly 0 (see the first
    test); coupled, it oscillates with the gear's psi: as many zero crossings in the last
    second (the 47 Hz shimmy), in a fixed phase (correlation below -0.5 in the decay and
    in the growth) and in proportion (its amplitude follows psi's, which changes 100-fold,
    within a factor 2). The other way, the aircraft's accelerating V carries the gear
    through its onset (next test)."""
    r = runs(master, 0.001, every=None)
    t, psi, yaw = r["time"], r["psi"], r["yawRate"]
    assert np.abs(yaw).max() > 1e-5
    last = t > STOP - 1.0
    crossings = lambda x: int(np.sum(np.diff(np.sign(x)) != 0))
    assert abs(crossings(yaw[last] - yaw[last].mean()) - crossings(psi[last])) <= 2
    assert crossings(psi[last]) == pytest.approx(2 * 47, abs=6)
    ratios = []
    for a, b in [(0.5, 1.5), (1.5, 3.0), (3.0, 4.5), (4.5, 6.0)]:
        m = (t > a) & (t <= b)
        assert np.corrcoef(psi[m], yaw[m])[0, 1] < -0.5, (a, b)
        ratios.append(np.abs(yaw[m]).max() / np.abs(psi[m]).max())
    assert max(ratios) < 2 * min(ratios), ratios


@pytest.mark.parametrize("step", STEPS)
@pytest.mark.parametrize("master", MASTERS)
def test_the_shimmy_first_decays_then_grows(runs, master, step):
    """The envelope of psi (max |psi| per 0.25 s) falls more than 100-fold, has its
    minimum where V passes the onset (t = 3.58 s, within half a second) and grows 5-fold
    by 6 s."""
    mid, amp = envelope(runs(master, step, every=None))
    low = int(np.argmin(amp))
    onset_time = (ONSET_SPEED - SPEED0) / ACCELERATION
    assert abs(mid[low] - onset_time) < 0.5, (mid[low], amp)
    assert amp[0] > 100 * amp[low]
    assert amp[-1] > 5 * amp[low]
    assert np.all(np.diff(amp[:low]) < 0)


# --- what each master is ----------------------------------------------------------------

@pytest.mark.parametrize("step", STEPS)
@pytest.mark.parametrize("master", MASTERS)
def test_the_master_is_a_jacobi_scheme_to_the_last_bit(runs, unpacked, ssp, master, step):
    """Each master equals, bit for bit (time and values), the hand-coded Jacobi loop with
    its clock and its first step's inputs (SEMANTICS): that is what examples/taxi/README.md
    says of them, and it accounts for every difference between them."""
    clock, first = SEMANTICS[master]
    reference = jacobi(unpacked, parameter_set(ssp), step, clock, first)
    r = runs(master, step, every=None)
    for k in ("time", *RECORDED):
        assert np.array_equal(bits(r[k]), bits(reference[k])), k


@pytest.mark.parametrize("step", STEPS)
def test_libcosim_and_ecos_agree_but_for_the_rounding_of_their_clocks(runs, step):
    """The same scheme and the same first inputs; ecos' clock adds h in double, libcosim's
    counts nanoseconds, so their doStep arguments differ by an ulp or so of t (1e-15 s at
    6 s, a relative 1e-12 of a step of 1 ms), which the run carries at that relative size
    (the oscillation only decays and then grows 15-fold): within 1e-9 of each signal's
    range. Not bit for bit."""
    a, b = runs("libcosim", step), runs("ecos", step)
    for k, d in max_differences(a, b).items():
        assert d <= 1e-9 * np.abs(a[k]).max(), (k, d)


def test_fmpy_agrees_with_the_others_within_their_discretisation_errors(runs):
    """FMPy's runner gives every connector 0 for the first step (gear at V = 0, Fz = 0,
    aircraft without the gear's moment), an error of order h like the Jacobi delay itself,
    but a larger one. Two first-order schemes differ by at most the sum of their errors,
    each estimated by halving the step (e(h) ~ |x(2h) - x(h)|): at 1 ms FMPy and ecos
    agree within twice that sum (a margin for the higher-order terms)."""
    f1, f2, e1, e2 = (runs(m, h) for m in ("fmpy", "ecos") for h in (0.001, 0.002))
    error_f, error_e = max_differences(f1, f2), max_differences(e1, e2)
    for k, d in max_differences(f1, e1).items():
        assert d <= 2 * (error_f[k] + error_e[k]), (k, d, error_f[k], error_e[k])


def test_halving_the_step_shrinks_the_differences_linearly(runs, capsys):
    """Zero-order hold of the coupling signals makes every master first order: the
    difference between successive steps h1 > h2, divided by h1 - h2, stays about constant
    (within a factor 4 over 10-5, 5-2 and 2-1 ms; order 0 or 2 would move it 5-fold). For
    libcosim and ecos, psi and the yaw rate are in the asymptotic range already: the
    order from the two halvings, log(d(10, 5) / d(2, 1)) / log 5, is within 0.75..1.3. The
    lateral drift y, an integral of the yaw of the first oscillations (47 Hz: 10 ms is half
    a period), and FMPy's first step, are not yet at 5 to 10 ms."""
    pairs = list(zip(STEPS[::-1][:-1], STEPS[::-1][1:]))  # (10, 5), (5, 2), (2, 1) ms
    lines = ["", "max |difference| between successive communication steps (10 ms samples, 0..6 s)",
             f"{'master':9} {'steps ms':>9} {'|dpsi| rad':>11} {'|dr| rad/s':>11} {'|dy| m':>11}"
             f" {'order psi':>9} {'order r':>8} {'order y':>8}"]
    table = {}
    for master in MASTERS:
        d = [max_differences(runs(master, h1), runs(master, h2)) for h1, h2 in pairs]
        table[master] = d
        order = {k: np.log(d[0][k] / d[2][k]) / np.log(5) for k in COMPARED}
        for (h1, h2), row in zip(pairs, d):
            lines.append(f"{master:9} {f'{h1 * 1e3:g}-{h2 * 1e3:g}':>9}"
                         + "".join(f" {row[k]:11.3e}" for k in COMPARED))
        lines[-1] += "".join(f" {order[k]:>8.2f}" for k in COMPARED)
        for k in COMPARED:
            per_ms = [row[k] / ((h1 - h2) * 1e3) for (h1, h2), row in zip(pairs, d)]
            assert max(per_ms) < 4 * min(per_ms), (master, k, per_ms)
            assert d[2][k] < d[0][k], (master, k)
        if master != "fmpy":
            for k in ("psi", "yawRate"):
                assert 0.75 < order[k] < 1.3, (master, k, order[k])
    with capsys.disabled():
        print("\n".join(lines))


# --- the monolithic reference -------------------------------------------------------------

# The shimmy frequency at the onset on the aircraft (hopf --on-aircraft): 47.09 Hz.
SHIMMY_OMEGA = 2 * np.pi * 47.09


@pytest.fixture(scope="module")
def reference(shimmy):
    """The same taxi run with gear and aircraft integrated as one system (the project's
    integrator at its default tolerance), every millisecond from t = 0."""
    out = subprocess.run([shimmy, "simulate", "--on-aircraft", "--speed-ramp", "15:21",
                          "--duration", str(STOP), "--psi0-deg", "0.5",
                          "--output-interval", "0.001"],
                         capture_output=True, text=True, check=True).stdout
    names = out.splitlines()[0].split(",")
    rows = np.array([[float(x) for x in line.split(",")] for line in out.splitlines()[1:]])
    return {name: rows[:, i] for i, name in enumerate(names)}


def test_every_master_converges_to_the_monolithic_reference(runs, reference, capsys):
    """The difference from the monolithic run in psi, the yaw rate r and the lateral
    path y at 1, 2, 5 and 10 ms. A Jacobi step holds each FMU's inputs over the step,
    which delays them by h/2 on average; at the shimmy frequency a signal delayed so
    differs from the true one by up to phi = omega h / 2 of its amplitude (0.15 at
    1 ms). The aircraft's r is driven by the gear's loads through that delay: within phi
    of its range. psi's own error grows with the oscillation (a phase error that
    accumulates while the amplitude decays 700-fold and grows back): in each second of
    the run within phi of psi's amplitude in that second. The path y integrates the side-slip v and the
    heading (y' = u sin(heading) + v cos(heading)), so its error is at most phi times
    the integral of |v| + u |heading|, the heading bounded by the integral of |r|:
    taken from the reference itself. And first order: halving the step from 2 to 1 ms
    halves every difference (ratio 1.6 to 2.5). FMPy's runner feeds every connection 0
    over the first step (the gear at V = 0 and F_z = 0, the aircraft without the gear's
    moment: an error of order h with a larger constant, which r and y carry through the
    whole run): it is held to first order, and to the bound in psi after the first
    second."""
    step = 0.001
    phi = SHIMMY_OMEGA * step / 2
    t = reference["time"]
    heading_bound = np.cumsum(np.abs(reference["yawRate"])) * step
    path_bound = phi * np.sum(np.abs(reference["lateralVelocity"]) + reference["V"] * heading_bound) * step
    last_second = reference["time"] > STOP - 1.0
    # (psi's bound is per second: printed for the last, where its largest error is)
    bound = {"psi": phi * np.max(np.abs(reference["psi"][last_second])),
             "yawRate": phi * np.ptp(reference["yawRate"]), "y": path_bound}
    seconds = [(a, a + 1.0) for a in range(int(STOP))]
    m = int(round(SAMPLE / step))
    sampled = {k: v[m::m] for k, v in reference.items()}
    lines = ["", "max |difference| from the monolithic reference (10 ms samples, 0..6 s)",
             f"{'master':9} {'step ms':>8} {'|dpsi| rad':>11} {'|dr| rad/s':>11} {'|dy| m':>11}"]
    for master in MASTERS:
        d = {}
        for h in STEPS:
            r = runs(master, h)
            assert np.allclose(r["time"], sampled["time"], rtol=0, atol=1e-9)
            d[h] = {k: np.max(np.abs(r[k] - sampled[k])) for k in COMPARED}
            lines.append(f"{master:9} {h * 1e3:>8g}" + "".join(f" {d[h][k]:11.3e}" for k in COMPARED))
        r = runs(master, step)
        for a, b in seconds[1:] if master == "fmpy" else seconds:
            window = (r["time"] > a) & (r["time"] <= b)
            error = np.max(np.abs(r["psi"][window] - sampled["psi"][window]))
            assert error <= phi * np.max(np.abs(sampled["psi"][window])), (master, a, error)
        if master != "fmpy":
            for k in ("yawRate", "y"):
                assert d[step][k] <= bound[k], (master, k, d[step][k], bound[k])
        for k in COMPARED:
            assert 1.6 < d[0.002][k] / d[step][k] < 2.5, (master, k, d[0.002][k] / d[step][k])
    lines.append(f"{'bound':9} {step * 1e3:>8g}" + "".join(f" {bound[k]:11.3e}" for k in COMPARED))
    assert len(t) == int(round(STOP / step)) + 1
    with capsys.disabled():
        print("\n".join(lines))


# --- FMI 3.0 -----------------------------------------------------------------------------

@pytest.mark.parametrize("step", (0.001, 0.01))
def test_ecos_runs_the_fmi3_package_as_the_fmi2_one_to_the_last_bit(ssp, ssp3, step):
    """ecos reads the package with the FMI 3.0 archives unchanged (libcosimpy 0.0.6's
    libcosim refuses FMI 3.0, FMPy's SSP runner instantiates FMI 2.0 only): the same run."""
    three, two = run(ssp3, "ecos", step, every=None), run(ssp, "ecos", step, every=None)
    for k in ("time", *RECORDED):
        assert np.array_equal(bits(three[k]), bits(two[k])), k


# --- timing ------------------------------------------------------------------------------

@pytest.mark.skipif(os.environ.get("SHIMMY_SSP_BENCH") != "1", reason="timing: SHIMMY_SSP_BENCH=1")
def test_libcosim_wall_time_of_a_60_s_taxi_at_1_ms(ssp, capsys):
    """The package in libcosim for 60 s of simulated time at 1 ms (60 000 steps; the
    aircraft accelerates on to 75 m/s), no observer: the wall time, best of three."""
    times = []
    for _ in range(3):
        start = time.perf_counter()
        execution = CosimExecution.from_ssp_file(ssp, step_size=1_000_000)
        assert execution.simulate_until(60_000_000_000)
        times.append(time.perf_counter() - start)
        assert execution.status().current_time == 60_000_000_000
    with capsys.disabled():
        print(f"\nlibcosim, 60 s taxi at 1 ms: {min(times):.2f} s wall (best of 3; all: "
              + ", ".join(f"{t:.2f}" for t in times) + ")")


def test_a_von_schlippe_gear_on_the_aircraft_converges_at_first_order(unpacked, ssp, capsys):
    """The same taxi with von Schlippe's tyre (consistent signs, `vonSchlippeKinematics`
    2), whose trace the gear keeps on the ground while the airframe side-slips and yaws
    over it (docs/model.md, "von Schlippe on a moving airframe"). Stepped as libcosim
    steps it (the hand-coded Jacobi loop, which equals libcosim to the bit above) at 4, 2
    and 1 ms: halving the step halves the differences in psi and the yaw rate (first
    order, ratio 1.6 to 2.6), so the co-simulated run has a limit that does not depend on
    the communication step. And the tyre is the one that acts: with these signs its onset
    lies far above the taxi's 21 m/s (47 m/s on a rigid mount), so the shimmy that grows
    with Somieski's tyre after 3.6 s dies out here."""
    values = parameter_set(ssp)
    gear = [p for p in values["gear"] if p[0] != "tyreModel"]
    values = {**values, "gear": gear + [("tyreModel", "Integer", 2),
                                        ("vonSchlippeKinematics", "Integer", 2)]}
    steps = (0.004, 0.002, 0.001)
    every = steps[0]
    sampled = {}
    for h in steps:
        full = jacobi(unpacked, values, h, *SEMANTICS["libcosim"])
        m = int(round(every / h))
        sampled[h] = {k: v[m - 1::m] for k, v in full.items()}
    d = [max_differences(sampled[a], sampled[b]) for a, b in zip(steps, steps[1:])]
    lines = ["", "von Schlippe (consistent signs) on the aircraft, Jacobi at 4, 2, 1 ms:"]
    for (a, b), row in zip(zip(steps, steps[1:]), d):
        lines.append(f"  {a * 1e3:g}-{b * 1e3:g} ms: " + ", ".join(f"|d{k}| {row[k]:.3e}" for k in COMPARED))
    with capsys.disabled():
        print("\n".join(lines))
    for k in ("psi", "yawRate"):
        ratio = d[0][k] / d[1][k]
        assert 1.6 < ratio < 2.6, (k, ratio, d)
    somieski = run(ssp, "libcosim", 0.001, every=every)
    last = lambda r: np.abs(r["psi"][r["time"] > STOP - 1]).max()
    with capsys.disabled():
        print(f"  max |psi| over the last second: {last(sampled[0.001]):.3e} rad "
              f"(Somieski {last(somieski):.3e} rad)")
    assert last(sampled[0.001]) < 1e-3 * last(somieski)
