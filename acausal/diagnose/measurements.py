"""Measurement sets: ``measurement.yaml`` and the CSV files of the tests it lists.

A measurement set is a folder::

    assembly: assemblies/monotube_on_rig.yaml        # the baseline model of the unit
    design: {design_space: catalogs/paper_table6.yaml, codes: {x1: 4, ...}}
    parameters: {damper.bleed.area: 1.0e-6}          # instead of, or on top of, design
    repeatability: {force_percent: 2.0, psd_dB: 1.5} # optional (these are the defaults)
    conditions: {oil_temperature_K: 309}             # optional, recorded
    tolerances: {damper.rebound_valve.shim_thickness: 5}   # optional: ± per cent, for diagnose
    gains: {force_percent: 2, displacement_percent: 3}     # optional (these are the defaults)
    effects: {friction: {between: [damper.rod, damper.body]}}  # optional: where effects act
    tests:
      - {file: fv_0p13.csv, procedure: fv, peak_velocity: 0.13, amplitude: 0.025}
      - {file: nvh.csv, procedure: nvh}
      - {file: fv_points.csv, procedure: fv_points}
      - {file: repeat.csv, procedure: fv_points, use: validation}   # never fitted

Paths resolve with :func:`acausal.model.paths.resolve_path` (this file's folder,
the working directory, the installed ``assemblies/`` and ``catalogs/``). A test's
``use`` is ``calibration`` (the default) or ``validation``. An ``fv`` test may give
the measured ``static_force`` [N] (load cell at rest at mid-stroke); otherwise the
model's static force is subtracted from the record.

CSV files: optional ``#`` comment lines, then a header. Time series (``fv``,
``nvh``): ``time`` [s], ``displacement`` [m, extension positive], ``force`` [N,
tension/rebound positive, gas force included], optionally ``acceleration``
[m/s²], ``pressure_rebound`` and ``pressure_compression`` [Pa, absolute]; ``nvh``
needs ``acceleration``. Peak points (``fv_points``, also what ``acausal simulate
--procedure fv`` writes as ``fv.csv``): ``velocity`` [m/s], ``direction``
(``rebound`` or ``compression``), ``force`` [N, gas-compensated magnitude],
optionally ``std`` [N]. A bad file raises :class:`~acausal.errors.InputDataError`
located at its line, naming the row and the column.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from acausal.design import load_design
from acausal.errors import (
    SHOWN_PATH_CHARACTERS,
    Location,
    SchemaError,
    UnknownNameError,
    did_you_mean,
    shorten,
)
from acausal.files import Table, read_table
from acausal.model.paths import resolve_path
from acausal.model.schema import (
    check_keys,
    expect_mapping,
    expect_number,
    expect_sequence,
    expect_string,
)
from acausal.model.yaml_source import load_yaml
from acausal.procedures.force_velocity import DIRECTIONS

USES = ("calibration", "validation")
DEFAULT_REPEATABILITY = {"force_percent": 2.0, "psd_dB": 1.5}
#: Transducer gain tolerances, ± per cent: the force and displacement channels.
DEFAULT_GAINS = {"force_percent": 2.0, "displacement_percent": 3.0}
TIME_SERIES_REQUIRED = ("time", "displacement", "force")
TIME_SERIES_OPTIONAL = ("acceleration", "pressure_rebound", "pressure_compression")
POINTS_REQUIRED = ("velocity", "direction", "force")
POINTS_OPTIONAL = ("std",)
# Test entry keys per procedure (beyond file, procedure, use).
TEST_OPTIONS = {
    "fv": ("peak_velocity", "amplitude", "static_force"),
    "nvh": ("duration",),
    "fv_points": (),
}
# Magnitudes no real damper test reaches in SI: a larger value means another unit
# (mm for m, mm/s for m/s, bar or MPa for Pa) was written.
PLAUSIBLE_LIMITS = {
    "displacement": (1.0, "m", "mm"),
    "velocity": (20.0, "m/s", "mm/s"),
    "force": (1.0e6, "N", "mN"),
    "std": (1.0e6, "N", "mN"),
    "acceleration": (1.0e5, "m/s²", "mm/s²"),
    "pressure_rebound": (1.0e9, "Pa", "mPa"),
    "pressure_compression": (1.0e9, "Pa", "mPa"),
}
# Absolute pressures of an oil damper are far above 1 kPa: a record whose largest
# value is below this was written in bar or MPa.
SMALLEST_PEAK_PRESSURE = 1.0e3
UNIFORM_SAMPLING = 0.01  # largest relative deviation of a time step from the median


@dataclass
class TimeSeries:
    """A measured record on a uniform time grid."""

    table: Table

    @property
    def sample_rate(self) -> float:
        return 1.0 / float(np.median(np.diff(self.table["time"])))


@dataclass
class ForcePoints:
    """Peak forces per velocity and direction (gas-compensated magnitudes [N])."""

    table: Table

    @property
    def velocity(self) -> np.ndarray:
        return self.table["velocity"]

    @property
    def direction(self) -> np.ndarray:
        return self.table["direction"]

    @property
    def force(self) -> np.ndarray:
        return self.table["force"]

    @property
    def std(self) -> np.ndarray | None:
        return self.table.columns.get("std")


@dataclass
class MeasuredTest:
    """One entry of ``tests:`` with its data."""

    file: str
    procedure: str
    use: str
    options: dict[str, float]
    data: TimeSeries | ForcePoints
    location: Location


@dataclass
class MeasurementSet:
    """A parsed ``measurement.yaml`` and its tests."""

    path: Path
    assembly: Path
    design: object | None
    parameters: dict[str, float]
    repeatability: dict[str, float]
    conditions: dict[str, float]
    tests: list[MeasuredTest] = field(default_factory=list)
    parameter_locations: dict[str, Location] = field(default_factory=dict)
    tolerances: dict[str, float] = field(default_factory=dict)
    gains: dict[str, float] = field(default_factory=lambda: dict(DEFAULT_GAINS))
    effects: dict[str, dict] = field(default_factory=dict)

    @property
    def location(self) -> Location:
        return Location(file=str(self.path))

    def base_parameters(self, model=None) -> dict[str, float]:
        """The unit's parameters: the decoded design, then ``parameters:`` on top.

        With a compiled ``model``, every design slot and every path set must be one
        of its parameters.
        """
        values: dict[str, float] = {}
        if self.design is not None:
            values.update(load_design(self.design, base_directory=self.path.parent, model=model))
        for path in self.parameters:
            if model is not None and path not in model.parameter_names:
                raise UnknownNameError(
                    f"parameters: no parameter '{shorten(path, SHOWN_PATH_CHARACTERS)}' "
                    f"in {model.metadata['title']}",
                    self.parameter_locations.get(path, self.location),
                    hint=did_you_mean(path, model.parameter_names, "parameters"),
                )
        values.update(self.parameters)
        return values


def load_measurement_set(folder: str | Path) -> MeasurementSet:
    """Read ``folder/measurement.yaml`` (or that file itself) and every test's CSV file.

    Raises
    ------
    acausal.errors.AcausalError
        A located error for a missing file, a malformed entry or a bad CSV file.
    """
    given = Path(folder)
    name = given if given.suffix in (".yaml", ".yml") else given / "measurement.yaml"
    document = load_yaml(resolve_path(name, where=Location(file=str(name))))
    data, path = document.data, document.path
    check_keys(
        data,
        ("design", "parameters", "repeatability", "conditions", "tolerances", "gains", "effects"),
        "measurement",
        required=("assembly", "tests"),
    )
    assembly = resolve_path(
        expect_string(data["assembly"], "assembly", data.location_of("assembly")),
        path,
        kind="assembly",
        where=data.location_of("assembly"),
    )
    repeatability = dict(DEFAULT_REPEATABILITY)
    repeatability.update(_numbers(data, "repeatability", tuple(DEFAULT_REPEATABILITY)))
    for key, value in repeatability.items():
        if not value > 0:
            raise SchemaError(
                f"repeatability.{key} must be positive, got {value:g}",
                data.location_of("repeatability"),
            )
    gains = dict(DEFAULT_GAINS)
    gains.update(_numbers(data, "gains", tuple(DEFAULT_GAINS)))
    tolerances = _numbers(data, "tolerances")
    for key, value in {**tolerances, **gains}.items():
        if not 0 <= value < 100:
            raise SchemaError(
                f"the tolerance of '{shorten(key, SHOWN_PATH_CHARACTERS)}' must be a percentage "
                f"from 0 to 100, got {value:g}",
                data.location_of("tolerances" if key in tolerances else "gains"),
            )
    effects = {
        str(name): dict(
            expect_mapping(options or {}, f"effects.{name}", data.location_of("effects"))
        )
        for name, options in expect_mapping(
            data.get("effects") or {}, "effects", data.location_of("effects")
        ).items()
    }
    tests_raw = expect_sequence(data["tests"], "tests", data.location_of("tests"))
    if not tests_raw:
        raise SchemaError("tests: the list is empty", data.location_of("tests"))
    tests = [
        _test(entry, tests_raw.location_of(index), path) for index, entry in enumerate(tests_raw)
    ]
    return MeasurementSet(
        path=path,
        assembly=assembly,
        design=data.get("design"),
        parameters=_numbers(data, "parameters"),
        repeatability=repeatability,
        conditions=_numbers(data, "conditions"),
        tests=tests,
        parameter_locations={
            str(name): data["parameters"].location_of(name) for name in data.get("parameters") or {}
        },
        tolerances=tolerances,
        gains=gains,
        effects=effects,
    )


def _numbers(data, key: str, allowed: tuple[str, ...] | None = None) -> dict[str, float]:
    raw = expect_mapping(data.get(key) or {}, key, data.location_of(key))
    if allowed is not None:
        check_keys(raw, allowed, key)
    return {
        str(name): expect_number(value, f"{key}.{name}", raw.location_of(name))
        for name, value in raw.items()
    }


def _test(entry, location: Location, referring: Path) -> MeasuredTest:
    entry = expect_mapping(entry, "tests item", location)
    procedure = expect_string(entry.get("procedure"), "procedure of a test", location)
    if procedure not in TEST_OPTIONS:
        raise SchemaError(
            f"tests: unknown procedure '{shorten(procedure)}'",
            location,
            hint=did_you_mean(procedure, TEST_OPTIONS, "measured procedures"),
        )
    check_keys(
        entry,
        ("use", *TEST_OPTIONS[procedure]),
        f"test of procedure {procedure}",
        required=("file", "procedure", *(("peak_velocity",) if procedure == "fv" else ())),
    )
    use = entry.get("use", "calibration")
    if use not in USES:
        raise SchemaError(
            f"tests: use '{shorten(use)}' is not one of {', '.join(USES)}",
            location,
            hint="validation tests are only predicted, never fitted",
        )
    options = {
        key: expect_number(entry[key], f"{key} of a test", location)
        for key in TEST_OPTIONS[procedure]
        if key in entry
    }
    for key in ("peak_velocity", "amplitude", "duration"):
        if key in options and not options[key] > 0:
            raise SchemaError(f"tests: {key} must be positive, got {options[key]:g}", location)
    file = expect_string(entry["file"], "file of a test", location)
    csv_path = resolve_path(file, referring, where=location)
    if procedure == "fv_points":
        data = read_force_points(csv_path)
    else:
        data = read_time_series(csv_path, require=("acceleration",) if procedure == "nvh" else ())
    return MeasuredTest(file, procedure, use, options, data, location)


# -- CSV ---------------------------------------------------------------------------------
def _check_magnitudes(table: Table) -> None:
    for name, (limit, unit, mistaken) in PLAUSIBLE_LIMITS.items():
        if name in table.columns:
            too_large = np.nonzero(np.abs(table[name]) > limit)[0]
            if too_large.size:
                row = int(too_large[0])
                raise table.error(
                    row,
                    name,
                    f"{table[name][row]:g} {unit} is beyond any damper test ({limit:g} {unit})",
                    hint=f"the column is in {unit}: was it written in {mistaken}?",
                )


def read_time_series(path: str | Path, require: tuple[str, ...] = ()) -> TimeSeries:
    """A measured record: strictly increasing, uniformly sampled time and plausible SI values."""
    optional = tuple(name for name in TIME_SERIES_OPTIONAL if name not in require)
    table = read_table(path, TIME_SERIES_REQUIRED + tuple(require), optional)
    time = table["time"]
    if time.size < 3:
        raise table.error(time.size - 1, "time", "a record needs at least three samples")
    steps = np.diff(time)
    bad = np.nonzero(steps <= 0)[0]
    if bad.size:
        raise table.error(
            int(bad[0]) + 1, "time", f"time {time[bad[0] + 1]:g} s does not increase", None
        )
    median = float(np.median(steps))
    uneven = np.nonzero(np.abs(steps - median) > UNIFORM_SAMPLING * median)[0]
    if uneven.size:
        row = int(uneven[0]) + 1
        raise table.error(
            row,
            "time",
            f"step {steps[row - 1]:g} s differs from the sampling interval {median:g} s",
            hint="the record must be uniformly sampled (resample it first)",
        )
    _check_magnitudes(table)
    for name in ("pressure_rebound", "pressure_compression"):
        if name in table.columns:
            values = table[name]
            if np.any(values < 0):
                row = int(np.nonzero(values < 0)[0][0])
                raise table.error(row, name, "an absolute pressure cannot be negative")
            if values.max() < SMALLEST_PEAK_PRESSURE:
                row = int(np.argmax(values))
                raise table.error(
                    row,
                    name,
                    f"the largest pressure is {values[row]:g} Pa",
                    hint="pressures must be absolute, in Pa (was it bar or MPa?)",
                )
    return TimeSeries(table)


def read_force_points(path: str | Path) -> ForcePoints:
    """Peak points ``velocity,direction,force[,std]``: positive velocities, magnitudes of force."""
    table = read_table(path, POINTS_REQUIRED, POINTS_OPTIONAL, text=("direction",))
    for row, direction in enumerate(table["direction"]):
        if direction not in DIRECTIONS:
            raise table.error(
                row,
                "direction",
                f"'{shorten(direction)}' is not a direction",
                hint="write rebound or compression",
            )
    for name, what in (
        ("velocity", "a peak velocity must be positive"),
        ("force", "the force must be a positive magnitude (gas-compensated, not signed)"),
        ("std", "a standard deviation must be positive"),
    ):
        if name in table.columns:
            bad = np.nonzero(table[name] <= 0)[0]
            if bad.size:
                raise table.error(int(bad[0]), name, f"{table[name][bad[0]]:g}: {what}")
    _check_magnitudes(table)
    return ForcePoints(table)
