"""Shim-stack valves: an axisymmetric Kirchhoff plate solver, a quasi-static valve and a dynamic one.

The plate solver (:func:`solve_annular_plate` and the helpers below it) is plain
numpy, evaluated once per design through :class:`DerivedParameter` helpers; the
valve's right-hand side only reads the resulting coefficients.

Plate model (Timoshenko & Woinowsky-Krieger, *Theory of
Plates and Shells*, 1959, §§15-18; Young & Budynas, *Roark's Formulas*, 7th ed.,
Table 11.2). On each segment of constant flexural rigidity D = E·Σt³/(12(1-ν²))
the axisymmetric deflection is

    w = C1 + C2·ln r + C3·r² + C4·r²·ln r + q·r⁴/(64·D),
    M_r = -D(w'' + ν·w'/r),   V = D(w'' + w'/r)'   (so 2π·r·V = -(load outside r)).

The plate is clamped at r = b (w = w' = 0). At every step radius w, w', M_r and V
are continuous, except that a ring load P at the step makes V jump by
P/(2π·r). The outer rim is free (M_r = 0) or guided (w' = 0), with
V(a) = -P/(2π·a) for a ring load at the rim. One 4N×4N linear solve gives all
constants. Free stacking: shims slide on each other, so D(r) sums t³ over the
shims covering r, all share the curvature, and shim i carries the stress
σ_r,i = 6·M_r·t_i/Σt³ (the thickest covering shim is the most stressed).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import sympy

from acausal.errors import InputDataError
from acausal.model.component import Component, DerivedParameter, Parameter, Port, Variable
from acausal.model.domains import HYDRAULIC
from acausal.model.smooth import signed_sqrt, smooth_ramp, smooth_sign
from acausal.model.symbols import der


class ValveDesignError(InputDataError, ValueError):
    """An inconsistent valve or plate geometry (raised once per design, before integration)."""


# ---------------------------------------------------------------------------------------
# Plate solver
# ---------------------------------------------------------------------------------------


def _basis(r: float) -> np.ndarray:
    """Rows: w, w', w'', (∇²w)' of the four homogeneous solutions at r."""
    lr = math.log(r)
    return np.array(
        [
            [1.0, lr, r * r, r * r * lr],
            [0.0, 1.0 / r, 2.0 * r, 2.0 * r * lr + r],
            [0.0, -1.0 / (r * r), 2.0, 2.0 * lr + 3.0],
            [0.0, 0.0, 0.0, 4.0 / r],
        ]
    )


def _particular(r: float, q: float, d: float) -> np.ndarray:
    """w, w', w'', (∇²w)' of q·r⁴/(64·D)."""
    c = q / (64.0 * d)
    return np.array([c * r**4, 4.0 * c * r**3, 12.0 * c * r**2, 32.0 * c * r])


@dataclass
class PlateSolution:
    """Constants of a solved stepped annular plate; evaluate w, M_r and stresses at any radius."""

    radii: np.ndarray  # segment boundaries b = r0 < r1 < ... < rN = a
    rigidity: np.ndarray  # D per segment [N·m]
    pressure: np.ndarray  # q per segment [Pa]
    constants: np.ndarray  # (N, 4)
    poisson: float

    def _segment(self, r: float) -> int:
        k = int(np.searchsorted(self.radii, r, side="right")) - 1
        return min(max(k, 0), len(self.rigidity) - 1)

    def _values(self, r: float, segment: int | None = None) -> np.ndarray:
        k = self._segment(r) if segment is None else segment
        return _basis(r) @ self.constants[k] + _particular(r, self.pressure[k], self.rigidity[k])

    def deflection(self, r: float) -> float:
        """w(r) [m]."""
        return float(self._values(r)[0])

    def slope(self, r: float) -> float:
        """w'(r) [1]."""
        return float(self._values(r)[1])

    def radial_moment(self, r: float, segment: int | None = None) -> float:
        """M_r(r) [N·m/m]; ``segment`` picks a side at a step radius."""
        k = self._segment(r) if segment is None else segment
        w, dw, ddw, _ = self._values(r, k)
        return float(-self.rigidity[k] * (ddw + self.poisson * dw / r))

    def max_moment_per_rigidity(self, points: int = 200) -> np.ndarray:
        """max |M_r|/D over each segment [1/m], sampled on each segment including both ends."""
        out = np.empty(len(self.rigidity))
        for k in range(len(self.rigidity)):
            grid = np.linspace(self.radii[k], self.radii[k + 1], points)
            out[k] = max(abs(self.radial_moment(r, k)) for r in grid) / self.rigidity[k]
        return out


def solve_annular_plate(
    radii,
    rigidity,
    *,
    poisson: float = 0.3,
    pressure=None,
    ring_loads=(),
    rim: str = "free",
) -> PlateSolution:
    """Solve a clamped stepped annular plate (Kirchhoff, axisymmetric) by one 4N×4N linear solve.

    Parameters
    ----------
    radii:
        Segment boundaries [m], increasing: clamp radius b first, outer rim a last.
    rigidity:
        Flexural rigidity D [N·m] of each of the N segments.
    pressure:
        Uniform pressure [Pa] on each segment (None: unloaded). Split the radii
        where a pressure range starts or ends.
    ring_loads:
        ``(radius, P)`` pairs [m, N]: total ring load P on a circle at a segment
        boundary (interior step or the rim a), positive in the +w direction.
    rim:
        ``"free"`` (M_r(a) = 0) or ``"guided"`` (w'(a) = 0).
    """
    radii = np.asarray(radii, dtype=float)
    rigidity = np.asarray(rigidity, dtype=float)
    n = len(rigidity)
    if len(radii) != n + 1 or np.any(np.diff(radii) <= 0.0) or radii[0] <= 0.0:
        raise ValveDesignError("radii must be n+1 increasing positive values for n segments")
    if np.any(rigidity <= 0.0):
        raise ValveDesignError("rigidities must be positive")
    if rim not in ("free", "guided"):
        raise ValveDesignError("rim must be 'free' or 'guided'")
    q = np.zeros(n) if pressure is None else np.asarray(pressure, dtype=float)
    scale = radii[-1]
    ring = {}
    for radius, load in ring_loads:
        i = int(np.argmin(abs(radii - radius)))
        if abs(radii[i] - radius) > 1e-9 * scale or i == 0:
            raise ValveDesignError(
                f"ring load at r = {radius} must sit on a step radius or the rim"
            )
        ring[i] = ring.get(i, 0.0) + load

    size = 4 * n
    matrix = np.zeros((size, size))
    rhs = np.zeros(size)
    row = 0

    def put(k, coefficients, value):
        nonlocal row
        matrix[row, 4 * k : 4 * k + 4] = coefficients
        rhs[row] = value
        row += 1

    # clamp: w(b) = w'(b) = 0
    basis, part = _basis(radii[0]), _particular(radii[0], q[0], rigidity[0])
    put(0, basis[0], -part[0])
    put(0, basis[1], -part[1])
    # steps: continuity of w, w', M_r, and V with the ring-load jump
    for i in range(1, n):
        r = radii[i]
        basis = _basis(r)
        left, right = i - 1, i
        pl = _particular(r, q[left], rigidity[left])
        pr = _particular(r, q[right], rigidity[right])
        moment = basis[2] + poisson * basis[1] / r  # M_r = -D·moment·C
        for quantity in (0, 1):
            matrix[row, 4 * left : 4 * left + 4] = basis[quantity]
            matrix[row, 4 * right : 4 * right + 4] = -basis[quantity]
            rhs[row] = pr[quantity] - pl[quantity]
            row += 1
        dl, dr = rigidity[left], rigidity[right]
        matrix[row, 4 * left : 4 * left + 4] = dl * moment
        matrix[row, 4 * right : 4 * right + 4] = -dr * moment
        rhs[row] = dr * (pr[2] + poisson * pr[1] / r) - dl * (pl[2] + poisson * pl[1] / r)
        row += 1
        # V(r+) - V(r-) = P/(2πr)
        matrix[row, 4 * right : 4 * right + 4] = dr * basis[3]
        matrix[row, 4 * left : 4 * left + 4] = -dl * basis[3]
        rhs[row] = ring.get(i, 0.0) / (2 * math.pi * r) - dr * pr[3] + dl * pl[3]
        row += 1
    # rim
    a, k = radii[-1], n - 1
    basis, part = _basis(a), _particular(a, q[k], rigidity[k])
    if rim == "free":
        put(k, basis[2] + poisson * basis[1] / a, -(part[2] + poisson * part[1] / a))
    else:
        put(k, basis[1], -part[1])
    put(k, rigidity[k] * basis[3], -ring.get(n, 0.0) / (2 * math.pi * a) - rigidity[k] * part[3])
    constants = np.linalg.solve(matrix, rhs).reshape(n, 4)
    return PlateSolution(radii, rigidity, q, constants, poisson)


def flexural_rigidity(thickness_cubed_sum: float, youngs_modulus: float, poisson: float) -> float:
    """D = E·Σt³/(12(1-ν²)) [N·m]."""
    return youngs_modulus * thickness_cubed_sum / (12.0 * (1.0 - poisson**2))


def plate_coefficients(ratio: float, load: str, rim: str, poisson: float = 0.3):
    """(kσ, kw) of a uniform annular plate clamped at b, a/b = ``ratio``.

    ``load="pressure"`` (q over b..a): σ_max = kσ·q·a²/t², w(a) = kw·q·a⁴/(E·t³);
    ``load="ring"`` (P at a): σ_max = kσ·P/t², w(a) = kw·P·a²/(E·t³). σ_max is the
    largest |σ_r| on the plate, found by sampling (it is at the clamp).
    """
    a, b, t, e = 1.0, 1.0 / ratio, 1.0, 1.0
    d = flexural_rigidity(t**3, e, poisson)
    if load == "pressure":
        plate = solve_annular_plate([b, a], [d], poisson=poisson, pressure=[1.0], rim=rim)
        return 6.0 * plate.max_moment_per_rigidity()[0] * d, plate.deflection(a)
    if load == "ring":
        plate = solve_annular_plate([b, a], [d], poisson=poisson, ring_loads=[(a, 1.0)], rim=rim)
        return 6.0 * plate.max_moment_per_rigidity()[0] * d, plate.deflection(a)
    raise ValveDesignError("load must be 'pressure' or 'ring'")


# ---------------------------------------------------------------------------------------
# Shim stacks
# ---------------------------------------------------------------------------------------


def stack_plate(shims, clamp_radius: float, youngs_modulus: float, poisson: float):
    """Radii, per-segment Σt³ and rigidity of a freely stacked set of shims clamped at b.

    ``shims`` is a sequence of ``(outer_radius, thickness)`` [m]; every shim must
    reach beyond the clamp. Segment k covers (r_k, r_k+1) and sums t³ over the
    shims whose outer radius is at least r_k+1.
    """
    shims = [(float(r), float(t)) for r, t in shims]
    if not shims or any(r <= clamp_radius or t <= 0.0 for r, t in shims):
        raise ValveDesignError("every shim needs thickness > 0 and a radius beyond the clamp")
    steps = sorted({r for r, _ in shims})
    radii = np.array([clamp_radius, *steps])
    cubes = np.array([sum(t**3 for r, t in shims if r >= outer) for outer in steps])
    return radii, cubes, flexural_rigidity(1.0, youngs_modulus, poisson) * cubes


def _with_radius(radii, cubes, radius):
    """Insert ``radius`` as a segment boundary (same Σt³ on both sides)."""
    if np.any(np.isclose(radii, radius, rtol=0.0, atol=1e-12)):
        return radii, cubes
    k = int(np.searchsorted(radii, radius)) - 1
    return np.insert(radii, k + 1, radius), np.insert(cubes, k, cubes[k])


def stack_response(
    shims,
    clamp_radius: float,
    load_radius: float,
    load: str = "pressure",
    youngs_modulus: float = 206e9,
    poisson: float = 0.3,
    probe_radius: float | None = None,
):
    """Response of a free stack (free rim) to a unit total load [N].

    ``load="pressure"``: 1 N spread as uniform pressure over b..load_radius;
    ``load="ring"``: a 1 N ring load at load_radius. Returns a dict with
    ``deflection`` w(load_radius) [m/N], ``probe`` w(probe_radius) [m/N] and
    ``stress`` [Pa/N], the largest |σ_r| = 6·|M_r|·t_i/Σt³ over radii and over the
    shims covering each radius (the thickest shim where it is present).
    """
    radii, cubes, _ = stack_plate(shims, clamp_radius, youngs_modulus, poisson)
    if not clamp_radius < load_radius <= radii[-1] * (1 + 1e-12):
        raise ValveDesignError("the load radius must lie between the clamp and the largest shim")
    load_radius = min(load_radius, radii[-1])
    radii, cubes = _with_radius(radii, cubes, load_radius)
    probe = load_radius if probe_radius is None else min(max(probe_radius, radii[0]), radii[-1])
    radii, cubes = _with_radius(radii, cubes, probe)
    rigidity = flexural_rigidity(1.0, youngs_modulus, poisson) * cubes
    inside = radii[1:] <= load_radius * (1 + 1e-12)
    if load == "pressure":
        q = 1.0 / (math.pi * (load_radius**2 - clamp_radius**2))
        plate = solve_annular_plate(
            radii, rigidity, poisson=poisson, pressure=np.where(inside, q, 0.0)
        )
    elif load == "ring":
        plate = solve_annular_plate(radii, rigidity, poisson=poisson, ring_loads=[(load_radius, 1)])
    else:
        raise ValveDesignError("load must be 'pressure' or 'ring'")
    curvature = plate.max_moment_per_rigidity()  # |M_r|/D per segment
    thickest = np.array(
        [max(t for r, t in shims if r >= outer * (1 - 1e-12)) for outer in radii[1:]]
    )
    # σ_i = 6·M_r·t_i/Σt³ = 6·(M_r/D)·D·t_i/Σt³ = 6·(M_r/D)·E/(12(1-ν²))·t_i
    stress = 6.0 * curvature * flexural_rigidity(1.0, youngs_modulus, poisson) * thickest
    return {
        "deflection": plate.deflection(load_radius),
        "probe": plate.deflection(probe),
        "stress": float(np.max(stress)),
    }


def pyramid_shims(count, thickness, largest_diameter, smallest_diameter):
    """``count`` shims of one thickness, diameters linear from largest (face) to smallest."""
    n = int(round(count))
    if n < 1 or abs(count - n) > 1e-9:
        raise ValveDesignError(f"shim_count must be a whole number >= 1, got {count}")
    if smallest_diameter > largest_diameter:
        raise ValveDesignError("minimal_shim_diameter must not exceed sealing_diameter")
    diameters = np.linspace(largest_diameter, smallest_diameter, n) if n > 1 else [largest_diameter]
    return [(d / 2.0, thickness) for d in diameters]


@lru_cache(maxsize=256)
def shim_stack_design(
    shim_thickness,
    shim_count,
    sealing_diameter,
    minimal_shim_diameter,
    clamp_diameter,
    seat_diameter,
    preload_deflection,
    hst_diameter,
    hst_thickness,
    youngs_modulus,
    poisson,
):
    """All once-per-design coefficients of :class:`ShimStackValve` (cached per design).

    Returns a dict:

    * ``compliance`` [m/N]: seat deflection per newton of port force, the force
      spread as uniform pressure over clamp..seat;
    * ``hst_ratio`` [1]: stack deflection at the HST radius over that at the seat,
      same load shape;
    * ``hst_reduction`` [1]: γ such that after engagement the seat deflection is
      x0 - γ·(ρ·x0 - g), from the linear contact between stack and HST shim
      (R = k_h·(w_h - g), solved exactly); 0 when the HST shim is inert;
    * ``hst_stiffness`` [N/m]: the HST shim's own rim stiffness (0 when inert);
    * ``lift_stress`` [Pa/m]: largest stress in the thickest shim per metre of
      seat deflection, pressure-load shape;
    * ``preload_stress`` [Pa]: the same under the seat's ring reaction at the
      preload deflection δ0 (the fatigue mean stress).
    """
    b = clamp_diameter / 2.0
    r_seat = seat_diameter / 2.0
    r_seal = sealing_diameter / 2.0
    if not b < minimal_shim_diameter / 2.0:
        raise ValveDesignError("minimal_shim_diameter must exceed clamp_diameter")
    if not b < r_seat <= r_seal:
        raise ValveDesignError("seat_diameter must lie in (clamp_diameter, sealing_diameter]")
    shims = pyramid_shims(shim_count, shim_thickness, sealing_diameter, minimal_shim_diameter)
    r_hst = min(hst_diameter / 2.0, r_seal)
    active = hst_diameter > clamp_diameter and hst_thickness > 0.0
    probe = r_hst if active else None
    pressure = stack_response(
        shims, b, r_seat, "pressure", youngs_modulus, poisson, probe_radius=probe
    )
    seat_ring = stack_response(shims, b, r_seat, "ring", youngs_modulus, poisson)
    compliance = pressure["deflection"]
    out = {
        "compliance": compliance,
        "lift_stress": pressure["stress"] / compliance,
        "preload_stress": seat_ring["stress"] / seat_ring["deflection"] * preload_deflection,
        "hst_ratio": 0.0,
        "hst_reduction": 0.0,
        "hst_stiffness": 0.0,
    }
    if active:
        # stack under a unit ring load at r_hst: deflection there (c_hh) and at the seat (c_sh)
        at_hst = stack_response(
            shims, b, r_hst, "ring", youngs_modulus, poisson, probe_radius=r_seat
        )
        c_hh, c_sh = at_hst["deflection"], at_hst["probe"]
        hst = stack_response([(r_hst, hst_thickness)], b, r_hst, "ring", youngs_modulus, poisson)
        k_h = 1.0 / hst["deflection"]
        out["hst_ratio"] = pressure["probe"] / compliance
        out["hst_reduction"] = c_sh * k_h / (1.0 + k_h * c_hh)
        out["hst_stiffness"] = k_h
    return out


_DESIGN_ARGUMENTS = (
    "shim_thickness",
    "shim_count",
    "sealing_diameter",
    "minimal_shim_diameter",
    "clamp_diameter",
    "seat_diameter",
    "preload_deflection",
    "hst_diameter",
    "hst_thickness",
    "youngs_modulus",
    "poisson",
)


def shim_stack_compliance(*design):
    """Seat deflection per newton of port force [m/N] (see :func:`shim_stack_design`)."""
    return shim_stack_design(*design)["compliance"]


def shim_stack_hst_ratio(*design):
    """Deflection at the HST radius over deflection at the seat [1]."""
    return shim_stack_design(*design)["hst_ratio"]


def shim_stack_hst_reduction(*design):
    """γ of the engaged HST stage [1]; 0 when inert."""
    return shim_stack_design(*design)["hst_reduction"]


def shim_stack_hst_stiffness(*design):
    """Rim stiffness of the HST shim alone [N/m]; 0 when inert."""
    return shim_stack_design(*design)["hst_stiffness"]


def shim_stack_lift_stress(*design):
    """Stress of the thickest shim per metre of seat deflection [Pa/m]."""
    return shim_stack_design(*design)["lift_stress"]


def shim_stack_preload_stress(*design):
    """Stress of the thickest shim at the preload deflection [Pa]."""
    return shim_stack_design(*design)["preload_stress"]


# ---------------------------------------------------------------------------------------
# Component
# ---------------------------------------------------------------------------------------


def _design(name):
    return DerivedParameter(
        function=globals()[f"shim_stack_{name}"],
        arguments=_DESIGN_ARGUMENTS,
        unit={
            "compliance": "m/N",
            "hst_ratio": "1",
            "hst_reduction": "1",
            "hst_stiffness": "N/m",
            "lift_stress": "Pa/m",
            "preload_stress": "Pa",
        }[name],
        description=(globals()[f"shim_stack_{name}"].__doc__ or "").split("(")[0].strip(),
    )


class ShimStackValve(Component):
    """Quasi-static shim-stack valve (one-way, opens for flow a → b): annular-plate stack + HST stage.

    Geometry: a pyramid of ``shim_count`` shims of ``shim_thickness`` whose
    diameters run linearly from ``sealing_diameter`` (face shim, on the seat) down
    to ``minimal_shim_diameter`` (equal diameters: a straight stack, the
    default), clamped at radius b = clamp_diameter/2, sealing on a seat land at
    r_s = seat_diameter/2. Free stacking (shims slide): D(r) = E·Σt³/(12(1-ν²)) over
    the shims covering r, and the thickest shim is the most stressed.

    Derived once per design by :func:`shim_stack_design` (Kirchhoff transfer-matrix
    plate, :func:`solve_annular_plate`; never in the right-hand side):
    c [m/N] seat deflection per newton of port force (the force Δp·A_port spread as
    uniform pressure over b..r_s); ρ [1] deflection at the HST radius per seat
    deflection; γ [1] the HST stage's reduction; s_lift [Pa/m] stress per seat
    deflection (pressure shape); k_h [N/m] the HST shim's rim stiffness (0 when
    inert; reported only); σ_pre [Pa] stress at the preload δ0 (seat ring
    reaction shape); Δp_crack = δ0/(c·A_port) [Pa] (valid when the HST stage
    has not engaged before crack; the equations below do not rely on it).

    Equations (Δp = a.p - b.p [Pa]):

        x0   = c·A_port·Δp                               free seat deflection [m]
        x_l  = x0 - γ·smax(ρ·x0 - g, w_h)                HST stage engaged past gap g
        x·(1 + κ·(x/t)²) = x_l                           membrane stiffening, solved in closed form:
        x    = (2/s)·sinh(asinh(1.5·s·x_l)/3),  s = sqrt(3κ)/t   (x = x_l when κ = 0)
        lift = smax(x - δ0, w_h)                         lift off the seat [m]
        A_c  = 2π·r_s·lift,  A = A_c·A_port/sqrt(A_c² + A_port²) + A_leak + A_bleed·open(Δp)
        open(Δp) = (1 + smooth_sign(Δp - p_tr, p_tr))/2  one-way bleed: 0 for Δp <= 0, 1 above 2·p_tr
        a.m_flow = Cd·A·sqrt(2ρ_oil)·signed_sqrt(Δp, p_tr),   a.m_flow + b.m_flow = 0
        bending_stress = σ_pre + s_lift·lift             thickest shim [Pa]

    HST stage: an HST shim (hst_diameter, hst_thickness) clamped behind the stack;
    once the stack's deflection at r_h = min(hst_diameter, sealing_diameter)/2
    exceeds the gap g the contact force R = k_h·(w_h - g) (k_h: the HST shim's
    rim stiffness) is solved linearly with the stack, which gives
    γ = c_sh·k_h/(1 + k_h·c_hh) (c_hh, c_sh: stack deflection at r_h and r_s per
    unit ring load at r_h). An HST shim not larger than the clamp is inert (γ = 0).

    Regularisations (C¹, declared widths): smax(x, w) = x·(1 + smooth_sign(x - w, w))/2
    is exactly 0 for x <= 0 and exactly x for x >= 2w, monotonic, with width
    w_h = ``lift_transition`` [m] (1 µm: small against 0.01-0.3 mm lifts);
    signed_sqrt with ``transition_pressure`` p_tr [Pa] (laminar region at small Δp);
    A_leak keeps the flow law defined when shut; the one-way bleed A_bleed
    (``bleed_area``: the notch or by-pass of this valve's direction, the paper's
    x8/x10) opens over 0..2·p_tr, so Δp·m_flow >= 0 holds everywhere. The series law
    A_c·A_p/sqrt(A_c² + A_p²) is (A_c⁻² + A_p⁻²)^(-1/2), smooth at A_c = 0.

    Membrane stiffening: linear plate theory holds to deflections of about t/2;
    beyond, the mid-plane stretches and the plate stiffens. The stack follows the
    one-term large-deflection law P ∝ x·(1 + κ·(x/t)²) (Timoshenko &
    Woinowsky-Krieger 1959, §96, approximate solution w0/h + 0.488·(w0/h)³ =
    q·a⁴/(64·D·h): κ = 0.488 for a clamped circular plate, ν = 0.3), applied
    to each shim of thickness t as the shims slide freely; κ = ``membrane_coefficient`` (0, the default, is linear
    theory). Its real root is the closed form above (monotonic, smooth, x ≈ x_l
    for x << t). The annular, free-rimmed stack has no published κ: the clamped
    plate's value is an assumption, to calibrate on F-v data with Cd.

    Assumptions: Kirchhoff plates with the one-term membrane law above;
    quasi-static (no shim inertia, no chatter); pressure acts on the port area
    only (no film-pressure or jet-force correction A_p(h), F_m); flow a → b
    opens the valve and reverse flow sees only A_leak (a check valve on the
    other side is a separate component); the stress law adds lift stress in the
    pressure shape to the preload stress in the seat-ring shape (exact at Δp = 0,
    an approximation above) and ignores the HST contact's effect on curvature;
    the HST gap is measured from the flat (unpreloaded) stack; the membrane law
    acts on the total deflection (HST stage included) and the stress law keeps the
    bending stress at the actual lift (membrane tension, of order κ·(x/t)² of it, is
    not added). Once open (no seat reaction) the lift is exact within this plate law
    and a linear HST contact.

    Sources: Timoshenko & Woinowsky-Krieger (1959); Merritt (1967) ch. 3 (orifice law);
    Young & Budynas, Roark's Formulas, 7th ed., Table 11.2; Czop & Wszołek,
    Appl. Sci. 15, 12297 (2025) (design ranges, stress levels).
    """

    a = Port(HYDRAULIC, description="inlet: flow a → b lifts the stack")
    b = Port(HYDRAULIC, description="outlet")

    shim_thickness = Parameter(0.2e-3, unit="m", bounds=(0.0, None), description="t per shim")
    shim_count = Parameter(3.0, bounds=(1.0, 20.0), description="number of shims n (whole)")
    sealing_diameter = Parameter(30e-3, unit="m", bounds=(0.0, None), description="face shim OD")
    minimal_shim_diameter = Parameter(
        30e-3, unit="m", bounds=(0.0, None), description="smallest shim OD (= sealing: straight)"
    )
    clamp_diameter = Parameter(20e-3, unit="m", bounds=(0.0, None), description="clamp washer OD")
    seat_diameter = Parameter(28e-3, unit="m", bounds=(0.0, None), description="seat land Ø")
    preload_deflection = Parameter(
        0.02e-3, unit="m", bounds=(0.0, None), description="seat preload δ0 at the seat"
    )
    hst_diameter = Parameter(
        20e-3, unit="m", bounds=(0.0, None), description="HST shim OD (<= clamp: inert)"
    )
    hst_gap = Parameter(0.1e-3, unit="m", bounds=(0.0, None), description="HST gap g")
    hst_thickness = Parameter(0.2e-3, unit="m", bounds=(0.0, None), description="HST shim t")
    port_area = Parameter(1.0e-4, unit="m^2", bounds=(0.0, None), description="port throat")
    leak_area = Parameter(1.0e-9, unit="m^2", bounds=(0.0, None), description="always open")
    bleed_area = Parameter(
        0.0, unit="m^2", bounds=(0.0, None), description="one-way bleed in the opening direction"
    )
    discharge_coefficient = Parameter(0.7, bounds=(0.0, 1.0))
    density = Parameter(870.0, unit="kg/m^3", bounds=(0.0, None))
    youngs_modulus = Parameter(206e9, unit="Pa", bounds=(0.0, None))
    poisson = Parameter(0.3, bounds=(0.0, 0.5))
    transition_pressure = Parameter(1.0e3, unit="Pa", bounds=(0.0, None))
    lift_transition = Parameter(1.0e-6, unit="m", bounds=(0.0, None), description="smax width")
    membrane_coefficient = Parameter(
        0.0, bounds=(0.0, 5.0), description="κ of x(1 + κ(x/t)²), 0: linear plate"
    )

    compliance = _design("compliance")
    hst_ratio = _design("hst_ratio")
    hst_reduction = _design("hst_reduction")
    hst_stiffness = _design("hst_stiffness")  # reported, not used by the equations
    lift_stress = _design("lift_stress")
    preload_stress = _design("preload_stress")
    membrane_scale = DerivedParameter(
        lambda c: sympy.sqrt(3 * c.membrane_coefficient) / c.shim_thickness,
        unit="1/m",
        description="s = sqrt(3κ)/t of the membrane law",
    )
    crack_pressure = DerivedParameter(
        lambda c: (
            c.preload_deflection
            * (1 + c.membrane_coefficient * (c.preload_deflection / c.shim_thickness) ** 2)
            / (c.compliance * c.port_area)
        ),
        unit="Pa",
        description="Δp at which the stack leaves the seat",
    )

    lift = Variable(start=0.0, unit="m", nominal=1e-4, description="lift off the seat")
    bending_stress = Variable(
        start=0.0, unit="Pa", nominal=1e8, description="thickest shim, largest over the radius"
    )

    def static_lift(self, dp):
        """The quasi-static lift off the seat at Δp [m] (class docstring)."""
        width = self.lift_transition
        free = self.compliance * self.port_area * dp
        linear = free - self.hst_reduction * smooth_ramp(
            self.hst_ratio * free - self.hst_gap, width
        )
        scale = self.membrane_scale
        linear_plate = sympy.Eq(scale, 0)
        # a unit stand-in keeps the unused branch finite where parameters are precomputed
        usable = sympy.Piecewise((1, linear_plate), (scale, True))
        stretched = 2 / usable * sympy.sinh(sympy.asinh(sympy.Rational(3, 2) * usable * linear) / 3)
        seat = sympy.Piecewise((linear, linear_plate), (stretched, True))
        return smooth_ramp(seat - self.preload_deflection, width)

    def lift_equation(self, dp):
        """The lift's equation: here it is the quasi-static lift."""
        return self.lift - self.static_lift(dp)

    def equations(self):
        dp = self.a.p - self.b.p
        curtain = 2 * sympy.pi * (self.seat_diameter / 2) * self.lift
        bleed_open = (1 + smooth_sign(dp - self.transition_pressure, self.transition_pressure)) / 2
        area = (
            curtain * self.port_area / sympy.sqrt(curtain**2 + self.port_area**2)
            + self.leak_area
            + self.bleed_area * bleed_open
        )
        flow = (
            self.discharge_coefficient
            * area
            * sympy.sqrt(2 * self.density)
            * signed_sqrt(dp, self.transition_pressure)
        )
        return [
            self.lift_equation(dp),
            self.a.m_flow + self.b.m_flow,
            self.a.m_flow - flow,
            self.bending_stress - (self.preload_stress + self.lift_stress * self.lift),
        ]


class DynamicShimStackValve(ShimStackValve):
    """Shim-stack valve whose lift has the stack's dynamics: a critically damped oscillator.

    Everything as :class:`ShimStackValve` (its docstring: geometry, flow law, stress,
    regularisations), except the lift, which follows the quasi-static lift through

        der(lift) = lift_rate
        der(lift_rate) = ω²·(lift_static(Δp) − lift) − 2ζω·lift_rate,   ω = 2π·f_n

    the stack's effective mass on its stiffness (f_n = ``natural_frequency`` [Hz])
    with the squeezed oil film behind it as a linear damper (ζ =
    ``damping_ratio`` [1], 1 by default: critical). Lift and lift rate are states,
    starting at rest on the seat. f_n → ∞ is the quasi-static valve; the force
    lags it by about 2ζ/ω and the spectrum above ~f_n/3 carries the stack's
    roll-off. Assumptions: linear mass-spring-damper about the quasi-static lift
    (the stiffness law's nonlinearity enters through lift_static only); ζ >= 1,
    so that the step response does not overshoot and the lift stays >= 0 (a
    non-negative input through a non-negative impulse response): there is no seat
    contact to stop an underdamped stack, so chatter is not modelled; the flow law
    uses the dynamic lift.

    Sources: Benaziz et al., SAE 2013-01-1912 (2013); Czop & Sławik, "A high-frequency
    first-principle model of a shock absorber and servo-hydraulic tester", *Mech. Syst.
    Signal Process.* 25:1937 (2011); both model the stack's dynamics by a natural
    frequency and a damping ratio.
    """

    natural_frequency = Parameter(
        1.0e3, unit="Hz", bounds=(0.0, None), description="f_n of the stack on its stiffness"
    )
    damping_ratio = Parameter(1.0, bounds=(1.0, None), description="ζ, squeeze film (>= 1)")
    lift_rate = Variable(start=0.0, unit="m/s", nominal=0.1, description="der(lift)")

    def lift_equation(self, dp):
        return der(self.lift) - self.lift_rate

    def equations(self):
        dp = self.a.p - self.b.p
        omega = 2 * sympy.pi * self.natural_frequency
        return [
            *super().equations(),
            der(self.lift_rate)
            - (
                omega**2 * (self.static_lift(dp) - self.lift)
                - 2 * self.damping_ratio * omega * self.lift_rate
            ),
        ]
