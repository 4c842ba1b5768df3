"""The founding paper's damper, rig and coupled assemblies (issue 3).

``assemblies/monotube.yaml`` (Table 1 take-apart monotube), ``assemblies/mts858.yaml``
(Table 2 MTS 858 rig) and ``assemblies/monotube_on_rig.yaml`` (the coupled model: rod
through top mount and load cell to the frame, body on the actuator rod). Each is
compiled once per module (the monotube alone takes ~45 s of numba on 2 cores).

The sine test is X = 25 mm at 1 Hz (v_peak = 0.157 m/s) for 1.5 s; peaks are read
after 0.5 s. The load-cell force includes the static gas force -p_g0*A_r = -285 N
(the gas pushes the rod out, compressing the load cell); the paper's F-v tables are
gas-compensated, so the signs and magnitudes are checked on F + p_g0*A_r.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import acausal

ASSEMBLIES = Path(__file__).resolve().parent.parent / "assemblies"
MONOTUBE = ASSEMBLIES / "monotube.yaml"
RIG = ASSEMBLIES / "mts858.yaml"
COUPLED = ASSEMBLIES / "monotube_on_rig.yaml"
CASE_2 = ASSEMBLIES.parent / "catalogs" / "paper_case2.yaml"
# Tables 9/10, the paper's own case-2 model ("predicted"), N, at PAPER_V.
PAPER_CASE_2_MODEL = {
    "rebound": [119.02, 221.73, 316.13, 406.95, 780.16, 1202.28],
    "compression": [311.09, 468.09, 606.55, 735.75, 1236.23, 1762.33],
}

GAS_FORCE = 3.0e6 * 9.5033e-5  # p_g0 * A_r [N], Table 1
PROCEDURE_OUTPUTS = {
    "force",
    "stroke",
    "rod_acceleration",
    "shim_stress_rebound",
    "shim_stress_compression",
}
AMPLITUDE, FREQUENCY, DURATION = 0.025, 1.0, 1.5
# Tables 4/5 nominal, interpolated to 2*pi*f*X = 0.157 m/s (magnitudes, N).
PAPER_V = [0.13, 0.26, 0.39, 0.52, 1.05, 1.57]
PAPER_REBOUND = [200.0, 293.0, 374.0, 454.0, 785.0, 1152.0]
PAPER_COMPRESSION = [356.0, 571.0, 714.0, 835.0, 1326.0, 1853.0]


@pytest.fixture(scope="module")
def monotube():
    return acausal.load(MONOTUBE).check()


@pytest.fixture(scope="module")
def rig():
    return acausal.load(RIG).check()


@pytest.fixture(scope="module")
def coupled():
    return acausal.load(COUPLED).compile()


@pytest.fixture(scope="module")
def sine_run(coupled):
    times = np.linspace(0.0, DURATION, 3001)
    command = AMPLITUDE * np.sin(2 * np.pi * FREQUENCY * times)
    record = [
        "damper.rebound_on_rod.volume_now",
        "damper.rebound_on_body.volume_now",
        "damper.compression_on_rod.volume_now",
        "damper.compression_on_body.volume_now",
        "damper.gas.flange.s",
        "damper.gas.port.p",
    ]
    result = coupled.simulate(
        DURATION,
        inputs={"displacement_command": (times, command)},
        sample_rate=2000,
        rtol=1e-4,
        record=record,
    )
    return result


def test_monotube_checks_with_exposed_rod_and_body(monotube):
    """monotube.yaml: square, 4 states (free massless body), rod and body exposed."""
    report = monotube
    assert report["equations"] == report["unknowns"] == 45
    assert report["states"] == 4
    assert report["index"] >= 2
    assert any("rod" in note and "body" in note for note in report["notes"])
    assert {"stroke", "shim_stress_rebound", "shim_stress_compression"} <= set(report["outputs"])


def test_rig_checks_with_exposed_rod_and_command_input(rig):
    """mts858.yaml: square, 8 states (piston, 2 chambers, spool x2, PID x2, position)."""
    report = rig
    assert report["equations"] == report["unknowns"] == 43
    assert report["states"] == 8
    assert report["inputs"] == ["displacement_command"]
    assert any("rod" in note for note in report["notes"])


def test_coupled_model_compiles_with_the_procedure_signals(coupled):
    """monotube_on_rig.yaml: 12 states, one input, the five procedure outputs."""
    report = coupled.check_report()
    assert report["equations"] == report["unknowns"]
    assert report["states"] == 12
    assert report["inputs"] == ["displacement_command"]
    assert set(report["outputs"]) >= PROCEDURE_OUTPUTS
    assert not any("free ends" in note for note in report["notes"])


def _window(result):
    t = np.asarray(result.time)
    return t, t > 0.5


def test_stroke_follows_the_command(sine_run):
    """The rig tracks 25 mm at 1 Hz; stroke is extension positive, in phase with the command."""
    t, w = _window(sine_run)
    stroke = np.asarray(sine_run["stroke"])
    command = AMPLITUDE * np.sin(2 * np.pi * FREQUENCY * t)
    assert stroke[w].max() == pytest.approx(AMPLITUDE, rel=0.1)
    assert stroke[w].min() == pytest.approx(-AMPLITUDE, rel=0.1)
    assert np.corrcoef(stroke[w], command[w])[0, 1] > 0.99


def test_load_cell_force_signs_and_magnitudes(sine_run):
    """Gas-compensated load-cell force: rebound positive in extension, negative in compression.

    Magnitudes are asserted only to the order of the paper's band at 0.157 m/s
    (factor 3 either way); the measured values are printed.
    """
    t, w = _window(sine_run)
    force = np.asarray(sine_run["force"]) + GAS_FORCE
    stroke = np.asarray(sine_run["stroke"])
    velocity = np.gradient(stroke, t)
    extending = w & (velocity > 0.8 * 2 * np.pi * FREQUENCY * AMPLITUDE)
    compressing = w & (velocity < -0.8 * 2 * np.pi * FREQUENCY * AMPLITUDE)
    assert extending.any() and compressing.any()
    assert np.all(force[extending] > 0)
    assert np.all(force[compressing] < 0)
    v_peak = 2 * np.pi * FREQUENCY * AMPLITUDE
    paper_rebound = np.interp(v_peak, PAPER_V, PAPER_REBOUND)
    paper_compression = np.interp(v_peak, PAPER_V, PAPER_COMPRESSION)
    rebound, compression = force[w].max(), -force[w].min()
    print(
        f"\nv_peak {v_peak:.3f} m/s: rebound {rebound:.0f} N (paper {paper_rebound:.0f}), "
        f"compression {compression:.0f} N (paper {paper_compression:.0f})"
    )
    assert paper_rebound / 3 < rebound < 3 * paper_rebound
    assert paper_compression / 3 < compression < 3 * paper_compression


def _emulsion_density(p):
    """The emulsion law of components/oil.py at the monotube's parameters (Table 1)."""
    ratio = 1.0e-8
    x = ratio / (1 + ratio)
    liquid = 870.0 * np.exp((p - 1.0e5) / 1.6e9)
    return 1.0 / ((1 - x) / liquid + x * 296.8 * 309.0 / p)


def test_damper_oil_mass_is_conserved(sine_run):
    """Oil in rebound + compression chambers + the gas spring's oil space stays constant."""
    r = sine_run
    rebound_volume = np.asarray(r["damper.rebound_on_rod.volume_now"]) + np.asarray(
        r["damper.rebound_on_body.volume_now"]
    )
    compression_volume = (
        np.asarray(r["damper.compression_on_rod.volume_now"])
        + np.asarray(r["damper.compression_on_body.volume_now"])
        + 1.0e-3 * np.asarray(r["damper.gas.flange.s"])  # floating-piston oil space
    )
    mass = _emulsion_density(np.asarray(r["rebound_pressure"])) * rebound_volume
    mass = mass + _emulsion_density(np.asarray(r["damper.gas.port.p"])) * compression_volume
    assert mass[0] == pytest.approx(870.0 * 6.3814e-4 * np.exp(2.9e6 / 1.6e9), rel=1e-3)
    assert (mass.max() - mass.min()) / mass[0] < 1e-6


def test_shim_stresses_are_recorded_and_plausible(sine_run):
    """Both stacks open at 0.157 m/s: stress well above the preload stress (0 for the
    flat rebound stack), far below 600 MPa."""
    _, w = _window(sine_run)
    for name in ("shim_stress_rebound", "shim_stress_compression"):
        stress = np.asarray(sine_run[name])[w]
        assert np.all(np.isfinite(stress))
        assert stress.min() >= 0.0
        assert stress.max() > max(1.5 * stress.min(), 50e6)
        assert stress.max() < 600e6


def test_case_2_reproduces_the_papers_own_model_within_10_percent(coupled):
    """With the assumed valve geometry (chosen once, assemblies/README.md) the case-2
    design's peak forces lie within 10 % of the paper's case-2 model at all 12 points."""
    table = acausal.run_procedure(coupled, "fv", design=CASE_2)
    assert table["velocity"] == PAPER_V
    for direction, paper in PAPER_CASE_2_MODEL.items():
        deviation = np.asarray(table[direction]) / np.asarray(paper) - 1.0
        print(f"\n{direction}: " + " ".join(f"{100 * d:+.1f}%" for d in deviation))
        assert np.all(np.abs(deviation) < 0.10), (direction, deviation)


def test_case_2_peak_shim_stress_at_2p5_m_per_s_is_in_the_papers_range(coupled):
    """The paper found 100-600 MPa, and no configuration above 600 MPa at 2.5 m/s."""
    table = acausal.run_procedure(coupled, "stress", design=CASE_2)
    assert table["velocity"] == [1.5, 2.0, 2.5]
    for direction in ("rebound_MPa", "compression_MPa"):
        stresses = table[direction]
        assert 100.0 < stresses[-1] < 600.0, (direction, stresses)
        assert stresses == sorted(stresses)  # stress rises with velocity
