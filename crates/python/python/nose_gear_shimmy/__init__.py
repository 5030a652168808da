"""Aircraft nose-landing-gear shimmy from Python.

The same computations as the ``shimmy`` command line, with the same parameter names
(the FMU's: ``sigma``, ``cvs``, ``c``, ``e``, ``Iz``, ..., SI units), the same tyre
models and the same numbers to the last bit:

- :func:`simulate`: time history ``time, psi, psiDot, y, alpha, Fy, Mz`` (``shimmy simulate``);
- :func:`hopf`: exact shimmy-onset speed (``shimmy hopf --json``);
- :func:`bifurcation`: limit-cycle amplitude against speed (``shimmy bifurcation``);
- :func:`onset_curve`: onset speed against one parameter (``shimmy onset-curve``);
- :func:`study`: onset of many cases, on all cores (``shimmy study``);
- :func:`design_cases`: the cases of a sampling design, drawn as ``shimmy study`` draws them;
- :func:`margin` and :func:`sensitivity`: a study's fraction of cases with onset below a
  limit (``--limit``, with its Wilson interval) and its SRRC ranking.

Every function takes ``tyre=`` (``"somieski"``, ``"von-schlippe"``, ``"magic-formula"`` or
a ``tyreModel`` code) and ``set=`` (a dict of parameter values by FMU name, applied in
order, as ``--set NAME=VALUE``). A value outside its range raises :class:`ValueError`
with the command line's message (``parameter 'sigma' = -1 is invalid: it must be finite
and in [0.0001, 5] m``); a computation that fails raises :class:`ComputationError`. The
computations run with the GIL released, so Python threads go on meanwhile.

Options are the command line's, as keywords: ``--from``/``--to`` (speeds) are
``speed_from``/``speed_to``; ``--speed-ramp V0:V1`` is ``speed_ramp=(V0, V1)``; the others
keep their names with ``_`` for ``-``. Tables are returned as a dict of columns (NumPy
arrays for numbers, lists for texts), as a pandas DataFrame (``output="frame"``, if
pandas is installed) or as the command line's CSV text, byte for byte (``output="csv"``).
"""

from __future__ import annotations

import math
import os
from typing import Any, Dict, Iterable, List, Literal, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _native
from ._native import ComputationError

__all__ = [
    "ComputationError",
    "DEFAULT_LOAD",
    "DEFAULT_SPEED_RANGE",
    "bifurcation",
    "design_cases",
    "hopf",
    "margin",
    "onset_curve",
    "parameters",
    "sensitivity",
    "simulate",
    "study",
    "tyre_models",
]

#: Default vertical load F_z (N), as the command line's ``--load``.
DEFAULT_LOAD = 9000.0
#: Default speeds searched for Hopf points (m/s), as ``--from`` and ``--to``.
DEFAULT_SPEED_RANGE = (1.0, 150.0)

Number = Union[float, int]
Tyre = Union[str, int]
Settings = Union[Mapping[str, Union[Number, str]], Iterable[str], None]
Table = Dict[str, Union[np.ndarray, List[str]]]
TableOutput = Literal["dict", "frame", "csv"]

_TEXT_COLUMNS = {
    "study": {"tyre", "onset_criticality", "hopf_points", "status", "reason"},
    "bifurcation": {"branch", "event"},
    "onset_curve": {"curve"},
}


def tyre_models() -> Dict[str, int]:
    """The tyre models: ``{name: tyreModel code}`` (``somieski``: 1, ``von-schlippe``: 2, ...)."""
    return dict(_native.tyre_models())


def parameters() -> Dict[str, Tuple[float, str, str]]:
    """Every parameter by its FMU name: ``(default, unit, description)``."""
    return dict(_native.parameter_table())


def _settings(set: Settings) -> List[Tuple[str, Any]]:
    """``set=`` as ordered ``(name, value)`` pairs: a mapping, or ``"NAME=VALUE"`` texts."""
    if set is None:
        return []
    if isinstance(set, Mapping):
        items = list(set.items())
    elif isinstance(set, str):
        raise TypeError("set must be a dict {name: value} or a list of 'NAME=VALUE' texts")
    else:
        items = []
        for a in set:
            if not isinstance(a, str) or "=" not in a:
                raise ValueError(f"'{a}' is not of the form NAME=VALUE")
            name, value = a.split("=", 1)
            items.append((name.strip(), value.strip()))
    for name, _ in items:
        if not isinstance(name, str):
            raise TypeError(f"set: parameter names are texts, got {name!r}")
    return items


def _num(name: str, value: Any) -> float:
    """A number argument (int, float, NumPy scalar); a text is refused, not parsed."""
    if isinstance(value, (str, bytes)) or not hasattr(value, "__float__"):
        raise TypeError(f"{name} must be a number, got {value!r}")
    return float(value)


def _opt_num(name: str, value: Any) -> Optional[float]:
    return None if value is None else _num(name, value)


def _int(name: str, value: Any) -> int:
    if isinstance(value, bool) or not hasattr(value, "__index__"):
        raise TypeError(f"{name} must be an integer, got {value!r}")
    return int(value)


def _opt_int(name: str, value: Any) -> Optional[int]:
    return None if value is None else _int(name, value)


def _seed(value: Any) -> int:
    seed = _int("seed", value)
    if not 0 <= seed < 1 << 64:
        raise ValueError(f"seed must be an integer in [0, 2^64), got {seed}")
    return seed


def _check_output(output: str, allowed: Sequence[str]) -> None:
    if output not in allowed:
        raise ValueError(f"output must be one of {', '.join(map(repr, allowed))}, got {output!r}")


def _frame(columns: Mapping[str, Any]):
    try:
        import pandas as pd
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError("output='frame' needs pandas: pip install pandas") from e
    return pd.DataFrame(dict(columns))


def _columns(raw: Mapping[str, list], text: Iterable[str]) -> Table:
    """The native lists as NumPy arrays (floats, integers, booleans); texts stay lists."""
    text = set(text)
    out: Table = {}
    for name, values in raw.items():
        if name in text:
            out[name] = list(values)
        elif values and type(values[0]) is bool:
            out[name] = np.array(values, dtype=np.bool_)
        elif values and type(values[0]) is int:
            out[name] = np.array(values, dtype=np.int64)
        else:
            out[name] = np.array(values, dtype=np.float64)
    return out


def _table(what: str, raw: Any, output: str):
    if output == "csv":
        return raw
    table = _columns(raw, _TEXT_COLUMNS[what])
    return _frame(table) if output == "frame" else table


def table_from_csv(what: str, text: str, output: str = "dict"):
    """A table this package or ``shimmy`` wrote as CSV (``what``: ``"study"``,
    ``"bifurcation"`` or ``"onset_curve"``) as the same functions return it."""
    _check_output(output, ("dict", "frame", "csv"))
    if output == "csv":
        return text
    return _table(what, _native.parse_table(what, text), output)


def simulate(
    *,
    speed: Optional[float] = None,
    speed_ramp: Optional[Tuple[float, float]] = None,
    duration: float = 2.0,
    load: float = DEFAULT_LOAD,
    psi0_deg: Optional[float] = None,
    output_interval: float = 1e-3,
    tyre: Tyre = "somieski",
    set: Settings = None,
    inputs: Optional[Mapping[str, Union[float, Tuple[float, float]]]] = None,
    output: Literal["dict", "frame"] = "dict",
    on_aircraft: bool = False,
    aircraft: Optional[Mapping[str, float]] = None,
):
    """Time history of the gear, as ``shimmy simulate``.

    Samples at exactly t = k * ``output_interval`` from 0 to ``duration`` (s), the
    simulation advanced from one sample to the next as an FMU driven at that
    communication step.

    Args:
        speed: constant forward speed V (m/s, >= 0).
        speed_ramp: ``(V0, V1)``: V linear from V0 at t = 0 to V1 at ``duration`` (m/s).
            Give ``speed`` or ``speed_ramp``.
        duration: simulated time (s).
        load: vertical load F_z (N).
        psi0_deg: initial yaw angle in degrees (overrides the parameter ``psi0``, rad).
        output_interval: sample spacing (s).
        tyre: tyre model name or ``tyreModel`` code.
        set: parameter values by FMU name (SI units), e.g. ``{"sigma": 0.25}``.
        inputs: the gear's coupling to an airframe, as ``shimmy simulate --input``: by
            name (``vLat`` m/s, ``yawRate`` rad/s, ``steeringAngle`` rad,
            ``steeringTorque`` N m) a constant, or ``(start, end)`` linear over the
            duration, e.g. ``{"vLat": 0.3, "steeringAngle": (0.0, 0.1)}``.
        output: ``"dict"``: ``{column: numpy.ndarray}``; ``"frame"``: a pandas DataFrame.
        on_aircraft: the gear under the example aircraft, gear and aircraft integrated
            as one system (``shimmy simulate --on-aircraft``, the monolithic reference
            of the taxi co-simulation): the speed or ramp is the aircraft's, the load
            its static nose-wheel load (``load`` must stay at its default), and
            ``inputs`` may only hold a constant ``steeringAngle``, the steering command.
        aircraft: with ``on_aircraft``, the aircraft's parameters by FMU name, e.g.
            ``{"yawInertia": 20000.0}``.

    Returns:
        The columns ``time`` (s), ``psi`` (rad), ``psiDot`` (rad/s), ``y`` (m),
        ``alpha`` (rad), ``Fy`` (N), ``Mz`` (N m), float64, equal to the command line's
        CSV numbers bit for bit; with ``inputs``, also ``FxAirframe``, ``FyAirframe``
        (N) and ``MzAirframe`` (N m), the gear's loads on the airframe. With
        ``on_aircraft``, the columns of ``shimmy simulate --on-aircraft``: ``time``, the
        gear's ``psi``, ``psiDot``, ``y1``, the aircraft's ``lateralVelocity``,
        ``yawRate``, ``heading``, ``x``, ``y`` (lateral deviation), ``V`` and its main
        tyres' deflections, and ``FyAirframe``, ``MzAirframe``.

    Raises:
        ValueError: a parameter or option out of its range (the message names it and
            its range).
        ComputationError: the integration failed.
    """
    _check_output(output, ("dict", "frame"))
    ramp = None
    if speed_ramp is not None:
        v0, v1 = speed_ramp
        ramp = (_num("speed_ramp", v0), _num("speed_ramp", v1))
    if on_aircraft:
        columns = _simulate_on_aircraft(speed, ramp, duration, load, psi0_deg,
                                        output_interval, tyre, set, inputs, aircraft)
        return _frame(columns) if output == "frame" else columns
    if aircraft:
        raise ValueError("aircraft= needs on_aircraft=True")
    coupling = []
    for name, value in (inputs or {}).items():
        if isinstance(value, tuple):
            start, end = value
        else:
            start = end = value
        coupling.append((str(name), _num(f"inputs[{name!r}]", start), _num(f"inputs[{name!r}]", end)))
    raw = _native.simulate(
        tyre,
        _settings(set),
        _opt_num("speed", speed),
        ramp,
        _num("duration", duration),
        _num("load", load),
        _opt_num("psi0_deg", psi0_deg),
        _num("output_interval", output_interval),
        coupling,
    )
    columns = {name: np.frombuffer(data, dtype=np.float64) for name, data in raw.items()}
    return _frame(columns) if output == "frame" else columns


def _simulate_on_aircraft(speed, ramp, duration, load, psi0_deg, output_interval, tyre, set,
                          inputs, aircraft):
    if load != DEFAULT_LOAD:
        raise ValueError("on_aircraft: the load is the aircraft's static nose-wheel load; leave load at its default")
    if (speed is None) == (ramp is None):
        raise ValueError("give either speed or speed_ramp")
    duration = _num("duration", duration)
    if ramp is None:
        v0, rate = _num("speed", speed), 0.0
        ends = [("speed", v0)]
    else:
        v0 = ramp[0]
        rate = (ramp[1] - ramp[0]) / duration if duration > 0 else 0.0
        ends = [("speed_ramp start", ramp[0]), ("speed_ramp end", ramp[1])]
    for name, v in ends:
        if not (math.isfinite(v) and v >= 0.0):
            raise ValueError(f"{name} must be a finite speed >= 0 m/s, got {v}")
    # As the command line: a constant steering command; the other inputs are the
    # aircraft's, and may only be given as 0.
    steering = 0.0
    for name, value in (inputs or {}).items():
        start, end = value if isinstance(value, tuple) else (value, value)
        start = _num(f"inputs[{name!r}]", start)
        end = _num(f"inputs[{name!r}]", end)
        if name == "steeringAngle" and start == end:
            steering = start
        elif name == "steeringAngle":
            raise ValueError("on_aircraft takes a constant steering command (inputs={'steeringAngle': VALUE})")
        elif start != 0.0 or end != 0.0:
            raise ValueError(f"on_aircraft: inputs may only hold a constant steeringAngle (the steering command); {name} is the aircraft's")
    settings = _settings(set)
    if psi0_deg is not None:
        settings.append(("psi0", math.radians(_num("psi0_deg", psi0_deg))))
    raw = _native.simulate_on_aircraft(
        tyre, settings,
        [(str(k), _num(f"aircraft[{k!r}]", v)) for k, v in (aircraft or {}).items()],
        v0, rate, steering, duration, _num("output_interval", output_interval))
    return {name: np.frombuffer(data, dtype=np.float64) for name, data in raw.items()}


def hopf(
    *,
    speed_from: float = DEFAULT_SPEED_RANGE[0],
    speed_to: float = DEFAULT_SPEED_RANGE[1],
    load: float = DEFAULT_LOAD,
    tyre: Tyre = "somieski",
    set: Settings = None,
) -> Dict[str, Any]:
    """The exact shimmy-onset speed, as ``shimmy hopf --json``.

    Every crossing of the imaginary axis by a pair of roots of the linearised equations
    between ``speed_from`` and ``speed_to`` (m/s), with frequency and criticality (first
    Lyapunov coefficient).

    Returns:
        The object ``shimmy hopf --json`` prints: ``tyre``, ``hopf_speed`` (m/s, the
        first loss of stability, ``None`` if there is none), ``omega`` (rad/s),
        ``frequency_hz``, ``criticality`` (``"supercritical"``, ``"subcritical"`` or
        ``"degenerate"``), ``first_lyapunov``, ``scan``, ``unstable_roots_at_scan_ends``
        and ``crossings`` (a list of dicts: ``speed``, ``omega``, ``criticality``,
        ``first_lyapunov``, ``destabilising``). ``json.loads`` of the command line's
        output equals it.

    Raises:
        ValueError: a bad parameter or speed range.
        ComputationError: the root counting failed.
    """
    return _native.hopf(tyre, _settings(set), _num("speed_from", speed_from), _num("speed_to", speed_to), _num("load", load))


def bifurcation(
    *,
    speed_from: float,
    speed_to: float,
    method: Literal["continuation", "sweep"] = "continuation",
    load: float = DEFAULT_LOAD,
    step: float = 1.0,
    settle: float = 3.0,
    harmonics: int = 12,
    tyre: Tyre = "somieski",
    set: Settings = None,
    output: TableOutput = "dict",
):
    """Limit-cycle amplitude against speed, as ``shimmy bifurcation --csv``.

    Args:
        speed_from, speed_to: the speed range (m/s).
        method: ``"continuation"`` (periodic orbits with Floquet stability) or
            ``"sweep"`` (long simulations up and down in speed).
        step: sweep: speed spacing (m/s).
        settle: sweep: time simulated at each speed before the tail is recorded (s).
        harmonics: continuation (von Schlippe): harmonics of the harmonic balance (1-64).
        output: ``"dict"``, ``"frame"`` or ``"csv"`` (the command line's text).

    Returns:
        Columns ``speed`` (m/s), ``amplitude_psi`` (rad, half peak-to-peak),
        ``amplitude_y`` (m), ``period`` (s), ``stable`` (bool), ``branch``
        (``equilibrium``, ``cycle-1``, ... or ``up``/``down``), ``event`` and
        ``max_multiplier``.

    Raises:
        ValueError: a bad parameter or option.
        ComputationError: no branch to follow, or the continuation did not converge.
    """
    _check_output(output, ("dict", "frame", "csv"))
    raw = _native.bifurcation(
        tyre,
        _settings(set),
        _num("speed_from", speed_from),
        _num("speed_to", speed_to),
        str(method),
        _num("load", load),
        _num("step", step),
        _num("settle", settle),
        _int("harmonics", harmonics),
        output == "csv",
    )
    return _table("bifurcation", raw, output)


def onset_curve(
    *,
    param: str,
    param_from: float,
    param_to: float,
    speed_from: float = DEFAULT_SPEED_RANGE[0],
    speed_to: float = DEFAULT_SPEED_RANGE[1],
    points: int = 100,
    load: float = DEFAULT_LOAD,
    tyre: Tyre = "somieski",
    set: Settings = None,
    output: TableOutput = "dict",
):
    """Onset speed as a continuous curve against one parameter, as ``shimmy onset-curve --csv``.

    Args:
        param: the parameter varied, by its FMU name (``sigma``, ``cvs``, ``c``, ``e``, ...).
        param_from, param_to: its range (SI units), ``--from`` and ``--to``.
        speed_from, speed_to: speeds searched for the onset (m/s), ``--speed-from``/``--speed-to``.
        points: about this many points along the curve (2-10000).
        output: ``"dict"``, ``"frame"`` or ``"csv"``.

    Returns:
        Columns ``<param>``, ``speed`` (m/s), ``omega`` (rad/s) and ``curve`` (``"1"``,
        ``"2"``, ... along the continued curves, ``"scan"`` for the independent solves).
    """
    _check_output(output, ("dict", "frame", "csv"))
    raw = _native.onset_curve(
        tyre,
        _settings(set),
        str(param),
        _num("param_from", param_from),
        _num("param_to", param_to),
        _num("speed_from", speed_from),
        _num("speed_to", speed_to),
        _int("points", points),
        _num("load", load),
        output == "csv",
    )
    return _table("onset_curve", raw, output)


def _vary_specs(vary: Any) -> List[str]:
    """``vary=`` as ``NAME=LO:HI[:N]`` texts (numbers written so that they read back exactly)."""
    if vary is None:
        return []
    if isinstance(vary, str):
        return [vary]
    if isinstance(vary, Mapping):
        specs = []
        for name, r in vary.items():
            if isinstance(r, str):
                specs.append(f"{name}={r}")
                continue
            r = tuple(r)
            if len(r) not in (2, 3):
                raise ValueError(f"vary['{name}'] must be (lo, hi) or (lo, hi, n), got {r!r}")
            text = f"{name}={_num('vary', r[0])!r}:{_num('vary', r[1])!r}"
            if len(r) == 3:
                text += f":{_int('vary', r[2])}"
            specs.append(text)
        return specs
    specs = list(vary)
    for s in specs:
        if not isinstance(s, str):
            raise TypeError(f"vary: expected 'NAME=LO:HI' texts or a dict, got {s!r}")
    return specs


CaseTable = Any  # a pandas DataFrame, a list of dicts, a dict of columns, or a CSV path


def _case_rows(cases: CaseTable) -> Tuple[List[str], List[list]]:
    """A table of cases as ``(columns, rows)``; missing cells are ``None``."""
    if hasattr(cases, "columns") and hasattr(cases, "itertuples"):  # a pandas DataFrame
        columns = [str(c) for c in cases.columns]
        frame = cases.astype(object).where(cases.notna(), None)
        return columns, [list(r) for r in frame.itertuples(index=False, name=None)]
    if isinstance(cases, Mapping):
        columns = [str(c) for c in cases.keys()]
        values = [list(v) for v in cases.values()]
        lengths = {len(v) for v in values}
        if len(lengths) > 1:
            raise ValueError(f"cases: the columns have different lengths {sorted(lengths)}")
        return columns, [list(r) for r in zip(*values)]
    rows = list(cases)
    columns: List[str] = []
    for k, row in enumerate(rows):
        if not isinstance(row, Mapping):
            raise TypeError(f"cases: case {k + 1} is not a dict of parameter values: {row!r}")
        for name in row:
            if name not in columns:
                columns.append(str(name))
    return columns, [[row.get(c) for c in columns] for row in rows]


def design_cases(
    vary: Any,
    *,
    samples: Optional[int] = None,
    design: Literal["lhs", "sobol", "grid"] = "lhs",
    seed: int = 0,
    output: Literal["dict", "frame"] = "dict",
):
    """The cases of a sampling design, drawn as ``shimmy study --vary ... --design ... --seed ...``
    draws them (before any case runs, the same on every machine).

    Args:
        vary: the varied parameters: ``{"sigma": (0.25, 0.35), "cvs": (1e6, 1.5e6)}``
            (``(lo, hi, n)`` for n grid points on one axis) or ``["sigma=0.25:0.35", ...]``.
        samples: cases (lhs, sobol) or points per axis (grid).
        design: ``"lhs"`` (Latin hypercube), ``"sobol"`` (Owen-scrambled) or ``"grid"``.
        seed: seed of the lhs and sobol designs.

    Returns:
        ``{parameter: numpy.ndarray}`` in case order (or a DataFrame), to give to
        :func:`study` as ``cases=``, whole or in chunks.
    """
    _check_output(output, ("dict", "frame"))
    raw = _native.design_cases(
        _vary_specs(vary), _opt_int("samples", samples), str(design), _seed(seed)
    )
    columns = {name: np.array(v, dtype=np.float64) for name, v in raw.items()}
    return _frame(columns) if output == "frame" else columns


def study(
    cases: CaseTable = None,
    *,
    vary: Any = None,
    samples: Optional[int] = None,
    design: Optional[Literal["lhs", "sobol", "grid"]] = None,
    seed: Optional[int] = None,
    compute: Literal["onset", "amplitude"] = "onset",
    amplitude_at: Optional[Sequence[float]] = None,
    speed_from: float = DEFAULT_SPEED_RANGE[0],
    speed_to: float = DEFAULT_SPEED_RANGE[1],
    load: float = DEFAULT_LOAD,
    threads: Optional[int] = None,
    first_case: int = 1,
    tyre: Tyre = "somieski",
    set: Settings = None,
    output: TableOutput = "dict",
):
    """The onset of many cases, computed in parallel, as ``shimmy study``.

    The cases are either a table (``cases=``: a pandas DataFrame, a list of dicts, a dict
    of columns, or the path of a CSV file as ``--cases``) whose columns are FMU parameter
    names and optionally ``tyre`` (a model name or a ``tyreModel`` code), a missing or NaN
    cell keeping the base value; or a sampling design (``vary=``, ``samples=``,
    ``design=``, ``seed=``, as ``--vary``, ``--samples``, ``--design``, ``--seed``).
    ``tyre=`` and ``set=`` give the base parameter set.

    Args:
        compute: ``"onset"``, or ``"amplitude"`` (also the limit-cycle amplitude at each
            ``amplitude_at`` speed; default 25, 30, 40 m/s).
        amplitude_at: speeds (m/s) of the amplitude columns; implies ``"amplitude"``.
        speed_from, speed_to: speeds searched for Hopf points (m/s).
        threads: threads of this call (default: all cores, or ``RAYON_NUM_THREADS``).
        first_case: the number of the first case (a chunk of a larger study keeps its
            cases' numbers, see :mod:`nose_gear_shimmy.distributed`).
        output: ``"dict"``, ``"frame"`` or ``"csv"`` (``shimmy study``'s CSV, byte for byte).

    Returns:
        One row per case, in case order, with ``shimmy study``'s columns: ``case``,
        ``tyre``, the inputs, ``onset_speed``, ``onset_frequency_hz``,
        ``onset_criticality``, ``onset_first_lyapunov``, ``hopf_count``,
        ``hopf_points``, ``amplitude_psi_at_V``..., ``status`` and ``reason``. Numbers
        are float64 (NaN where the CSV cell is empty), ``case`` is int64.

    Raises:
        ValueError: a malformed table or specification (a case with a parameter out of
            its range does not raise: its row says ``invalid`` and why).
        ComputationError: the study could not run.
    """
    _check_output(output, ("dict", "frame", "csv"))
    if compute not in ("onset", "amplitude"):
        raise ValueError(f"compute must be 'onset' or 'amplitude', got {compute!r}")
    amplitude = [_num("amplitude_at", v) for v in (amplitude_at or [])]
    if compute == "amplitude" and not amplitude:
        amplitude = [25.0, 30.0, 40.0]
    columns = rows = path = None
    if cases is not None:
        given = [n for n, v in (("vary", vary), ("samples", samples), ("design", design), ("seed", seed)) if v is not None]
        if given:
            raise ValueError(f"cases cannot be combined with {', '.join(given)}: give a table or a design")
        if isinstance(cases, (str, os.PathLike)):
            path = os.fspath(cases)
        else:
            columns, rows = _case_rows(cases)
    raw = _native.study(
        tyre,
        _settings(set),
        columns,
        rows,
        path,
        _vary_specs(vary),
        _opt_int("samples", samples),
        "lhs" if design is None else str(design),
        0 if seed is None else _seed(seed),
        amplitude,
        _num("speed_from", speed_from),
        _num("speed_to", speed_to),
        _num("load", load),
        _opt_int("threads", threads),
        _int("first_case", first_case),
        output == "csv",
    )
    return _table("study", raw, output)


def _study_columns(results: Any) -> Tuple[List[str], List[List[float]], List[float], List[str]]:
    """A study table's parameter columns (those between ``tyre`` and ``onset_speed``),
    their values by case, the onset speeds (NaN for an empty cell) and the statuses."""
    if isinstance(results, str):
        results = table_from_csv("study", results)
    if hasattr(results, "columns") and hasattr(results, "to_numpy"):  # a DataFrame
        names = [str(n) for n in results.columns]
        column = lambda n: results[n].to_numpy()  # noqa: E731
    elif isinstance(results, Mapping):
        names = [str(n) for n in results]
        column = lambda n: results[n]  # noqa: E731
    else:
        raise ValueError("results: give the table study() returned (dict, DataFrame or CSV text)")
    if "tyre" not in names or "onset_speed" not in names or "status" not in names:
        raise ValueError("results: not a table of study() (no tyre, onset_speed or status column)")
    parameters = names[names.index("tyre") + 1:names.index("onset_speed")]
    n = len(column("status"))
    values = [np.asarray(column(p), dtype=np.float64) for p in parameters]
    inputs = [[float(v[i]) for v in values] for i in range(n)]
    onset = [float(v) for v in np.asarray(column("onset_speed"), dtype=np.float64)]
    status = [str(s) for s in column("status")]
    return parameters, inputs, onset, status


def margin(results: Any, limit: float) -> Dict[str, Any]:
    """The fraction of a study's cases whose shimmy onset lies below ``limit`` (m/s), as
    ``shimmy study --limit`` prints it.

    ``results`` is the table :func:`study` returned (dict, DataFrame or CSV text; also one
    assembled from chunks, as :func:`nose_gear_shimmy.distributed.study` does). Cases
    stable over the whole speed range count as above the limit, cases already unstable at
    its low end as below; invalid cases, and failed ones whose onset is unknown, are left
    out.

    Returns:
        ``{"limit", "cases", "below", "fraction", "wilson_95": (low, high)}``, the last the
        95 % Wilson score interval of the fraction.
    """
    columns, inputs, onset, status = _study_columns(results)
    return dict(_native.study_statistics(columns, inputs, onset, status, _num("limit", limit))["margin"])


def sensitivity(results: Any) -> Dict[str, Any]:
    """Which varied parameters the shimmy onset depends on most, as ``shimmy study`` prints
    it: the standardised rank-regression coefficients (SRRC) of the onset speed on the
    parameters that take more than one value, over the cases whose onset is placed.

    Returns:
        ``{"srrc": {parameter: coefficient}, "r2", "cases"}``, largest ``|SRRC|`` first.

    Raises:
        ValueError: no parameter varies, the onset is the same everywhere, or too few cases.
    """
    columns, inputs, onset, status = _study_columns(results)
    stats = _native.study_statistics(columns, inputs, onset, status, None)
    if "no_sensitivity" in stats:
        raise ValueError(f"no sensitivity ranking: {stats['no_sensitivity']}")
    s = stats["sensitivity"]
    return {"srrc": dict(s["srrc"]), "r2": s["r2"], "cases": s["cases"]}
