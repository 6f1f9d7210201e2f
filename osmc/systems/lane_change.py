"""Vehicle lane change (§2.7.2): the nonlinear bicycle model and its nominal lateral model.

Nonlinear model (eqs 2.83-2.92, l. 2474-2575), states and units::

    x = [x_E, y_E, theta_r, U, V, r]    m, m, rad, m/s, m/s, rad/s
    u = [delta]                          front steering angle, rad

    x_E' = U cos(theta_r) - V sin(theta_r)                       (2.83)
    y_E' = U sin(theta_r) + V cos(theta_r)
    theta_r' = r
    U' =  V r + [-A_rho U|U| + T_f/R_f + T_r/R_r + delta F_f] / m   (2.84)
    V' = -U r + [F_f + F_r - delta T_f/R_f] / m
    r' = [a F_f - b F_r - a delta T_f/R_f] / I_z

    alpha_f = delta + arctan((V + a r) / U),  alpha_r = arctan((V - b r) / U)   (2.85-2.86)
    F_f = -n C_r f_w(F_nf / n) f(|alpha_f|) sgn(alpha_f)  (and F_r with F_nr)  (2.87-2.92)
    F_nf = m g b / (a + b),  F_nr = m g a / (a + b)

Frame (that of eq. 2.83): x_E along the initial direction of travel, y_E to its left,
theta_r counter-clockwise; U and V are the body-frame velocity components forward and to
the left, r = theta_r'. F_f and F_r are the tire side forces, positive toward the body's
left, perpendicular to the wheel. The drive torques are held at the operating point of
the linearisation (l. 2604-2608): T_f = R_f A_rho U_nom^2 (it balances the drag at U_nom),
T_r = 0; the steering angle is the only input.

Decisions (the printed model is not self-consistent; each choice is tested):

1. Sign of delta. The printed nominal model has b_v = -63.389 < 0 (l. 2638): a positive
   steering angle pushes the car toward -y_E. We keep that convention (delta > 0 steers
   clockwise, toward -y_E) so that the controller designed on the printed nominal model
   drives the nonlinear model with the same sign.
2. Signs and arms of eqs 2.84-2.86. Read from the extracted text, the printed equations
   measure V to the *right* (U' = -V r + ..., V' = U r - F_f ..., alpha_f = delta -
   arctan((V - a r)/U), alpha_r = -arctan((V + b r)/U)), while eq. 2.83 measures it to the
   left; the printed yaw equation uses b for the front arm and a for the rear, against
   eqs 2.90/2.92 (a is the front distance: F_nf = m g b/(a+b)); the printed V' has the
   front and rear side forces with opposite signs. We write the rigid-body equations of
   the frame of 2.83 (above). With the printed tire law 2.89/2.91 unchanged, these are the
   equations whose linearisation gives the printed formulas for a_eta and b_v (l. ~2612)
   *with their printed signs*; the literal printed slip angles give a_eta > 0.
   The small-angle products of 2.84 (delta F_f, delta T_f/R_f) are kept as printed.
3. Slip-angle unit and C_r (Table 2.4 omits C_r). The breakpoints 4 and 8 of f (eq. 2.87)
   are degrees (tires saturate at 4-8 deg; 4-8 rad exceed pi/2), so f takes the slip angle
   in degrees and C_r is per degree.
4. Load law f_w (eq. 2.88) applies to the load of one tire, and an axle carries two
   tires: F_axle = 2 C_r f_w(F_n/2) f(|alpha|) sgn(alpha). With the axle load itself
   (F_nf = 7164 N > 4000 N: the second branch of f_w) no single C_r reproduces both
   printed coefficients (roots 1.3881/deg from a_eta, 1.4953/deg from b_v, see
   :func:`fit_tire_scale`); that branch is also implausible as printed, since f_w drops
   from 2000 N to 800 N across w = 4000 N (a heavier tire would grip less). With the
   per-tire load (3582 N and 2795 N, both on the first branch) both printed values round
   correctly for C_r in [0.3999954, 0.4000006] /deg; we use C_r = 0.4 /deg, the round
   value in that interval. (In radians C_r = 22.918 fits equally: the linearisation
   cannot tell the units apart; only the saturation does.)
5. g = 9.81 m/s^2 (not in Table 2.4). g only rescales C_r here (a_eta, b_v depend on
   C_r g); with g = 9.81 the recovered C_r is round.

Nominal lateral model (eqs 2.95-2.96), derived from the nonlinear one at the operating
point U = U_nom, V = theta_r = r = delta = 0 (:func:`nominal_lateral_model`)::

    y_E' = eta,   eta' = a_y y_E + a_eta eta + b_v delta + xi

with eta = y_E' = U sin(theta_r) + V cos(theta_r) (exactly), so eta' = U' sin(theta_r) +
V' cos(theta_r) + (U cos(theta_r) - V sin(theta_r)) r (eq. 2.94 before the small-angle
step). At the operating point eta' has the first-order terms a_eta V + c_r r + b_v delta
with a_eta = d eta'/dV = -(C_f + C_r)/(m U_nom), b_v = d eta'/d delta = -(C_f + T_f/R_f)/m
(C_f, C_r: axle cornering stiffnesses, N/rad, the slopes of the tire law at zero slip)
and a_y = d eta'/d y_E = 0; the text assigns the V coefficient to eta (eta = V + U theta_r
to first order), so xi collects -a_eta U_nom theta_r + c_r r and every higher-order term.

Kernels (:mod:`osmc.kernels`): the model is written once, ``bicycle_rates`` (x') and its
parts (``bicycle_slip_angles``, ``bicycle_tire_forces``, ``bicycle_body_forces``,
``axle_force``, ``slip_gain``, ``load_gain``), ``lateral_state_map`` ((y_E, eta)) and
``bicycle_domain`` (U > 0); the Python methods and functions call them. Where Python
would divide by U = 0 they give NaN.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from decimal import Decimal

import numpy as np
import scipy.optimize
from numba import types as nt

from osmc.kernels import DOMAIN, F8, HOLD, MAP, RATES, VEC, Terms, entry, kernel, rk4, vector
from osmc.systems.base import ContinuousPlant, DomainKernel, LinearPlant, RatesKernel

__all__ = [
    "LaneChangeVehicle",
    "NominalLateralModel",
    "TireScaleFit",
    "VehicleParameters",
    "fit_tire_scale",
    "load_gain",
    "nominal_lateral_model",
    "slip_gain",
    "tire_force",
]

_SLIP_UNITS = {"deg": 180.0 / math.pi, "rad": 1.0}


@kernel(F8(F8), inline=True)
def slip_gain(lam: float) -> float:
    """f(lambda) of eq. 2.87 for lambda = |alpha| >= 0 in the slip unit (degrees)."""
    if lam <= 4.0:
        return lam
    if lam < 8.0:
        return 0.125 * lam + 3.5
    return 4.5


@kernel(F8(F8), inline=True)
def load_gain(w: float) -> float:
    """f_w(w) of eq. 2.88 for a tire normal load w >= 0, N (returns N)."""
    if w <= 4000.0:
        return 0.5 * w
    return 0.05 * w + 600.0


@kernel(F8(F8, F8, F8, F8, F8), inline=True)
def axle_force(alpha: float, normal_load: float, n: float, C_r: float, unit: float) -> float:
    """Axle side force of eqs 2.89/2.91, N, for slip angle ``alpha`` (rad), axle load (N),
    n tires per axle, tire scale C_r and ``unit`` (slip unit per rad)."""
    lam = alpha * unit
    magnitude = n * C_r * load_gain(normal_load / n) * slip_gain(abs(lam))
    if lam > 0.0:
        return -magnitude
    if lam < 0.0:
        return magnitude
    return 0.0


@dataclass(frozen=True)
class VehicleParameters:
    """Table 2.4 (l. 2622-2632) and the constants the text leaves out.

    Attributes:
        m: total vehicle mass m, kg.
        I_z: yaw moment of inertia I_z, kg m^2.
        a: distance from the centre of gravity to the front axle a, m.
        b: distance from the centre of gravity to the rear axle b, m.
        R_f: effective rolling radius of the front tires R_f, m.
        R_r: effective rolling radius of the rear tires R_r, m.
        A_rho: aerodynamic drag coefficient A_rho, N s^2/m^2 (drag force A_rho U^2).
        I_delta: front steering-system inertia I_delta, kg m^2 (Table 2.4; unused: the
            model 2.84 takes the steering angle itself as the input).
        b_f: steering-system viscous damping b_f, N m s/rad (Table 2.4; unused, as I_delta).
        h: Table 2.4's 'h', m (not defined in the text; unused).
        C_r: tire scaling constant C_r of eqs 2.89/2.91, per slip unit (1/deg); not in
            Table 2.4, recovered from a_eta and b_v (module docstring, item 4).
        g: acceleration of gravity g, m/s^2 (not in Table 2.4).
        slip_unit: the unit f of eq. 2.87 takes the slip angle in, 'deg' or 'rad'.
        tires_per_axle: n, the tires sharing an axle load; f_w is evaluated at the load of
            one tire (item 4 of the module docstring; 1 is the literal axle-load reading).
    """

    m: float = 1300.2  # Table 2.4
    I_z: float = 1969.0  # Table 2.4
    a: float = 1.258  # Table 2.4
    b: float = 1.612  # Table 2.4
    R_f: float = 0.33  # Table 2.4
    R_r: float = 0.33  # Table 2.4
    A_rho: float = 0.36  # Table 2.4
    I_delta: float = 5.0  # Table 2.4
    b_f: float = 100.0  # Table 2.4
    h: float = 0.05  # Table 2.4
    C_r: float = 0.4  # recovered by fit_tire_scale (module docstring, item 4)
    g: float = 9.81
    slip_unit: str = "deg"
    tires_per_axle: int = 2

    def __post_init__(self) -> None:
        for name in ("m", "I_z", "a", "b", "R_f", "R_r", "C_r", "g"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"{name} must be > 0, got {value!r}")
        if not (math.isfinite(self.A_rho) and self.A_rho >= 0.0):
            raise ValueError(f"A_rho must be >= 0, got {self.A_rho!r}")
        if self.slip_unit not in _SLIP_UNITS:
            raise ValueError(
                f"slip_unit must be one of {sorted(_SLIP_UNITS)}, got {self.slip_unit!r}"
            )
        if not (isinstance(self.tires_per_axle, int) and self.tires_per_axle >= 1):
            raise ValueError(f"tires_per_axle must be an int >= 1, got {self.tires_per_axle!r}")

    @property
    def front_load(self) -> float:
        """F_nf = m g b / (a + b), N (eq. 2.90)."""
        return self.m * self.g * self.b / (self.a + self.b)

    @property
    def rear_load(self) -> float:
        """F_nr = m g a / (a + b), N (eq. 2.92)."""
        return self.m * self.g * self.a / (self.a + self.b)

    def cornering_stiffness(self, normal_load: float) -> float:
        """Slope of the axle tire law at zero slip, -dF/d alpha, N/rad (f'(0) = 1)."""
        n = self.tires_per_axle
        return n * self.C_r * load_gain(normal_load / n) * _SLIP_UNITS[self.slip_unit]


def tire_force(alpha: float, normal_load: float, params: VehicleParameters) -> float:
    """Axle side force of eqs 2.89/2.91, N, for slip angle ``alpha`` (rad) and axle load, N
    (kernel ``axle_force``)."""
    return axle_force(
        float(alpha),
        float(normal_load),
        float(params.tires_per_axle),
        float(params.C_r),
        _SLIP_UNITS[params.slip_unit],
    )


# The bicycle model's parameters p, in this order (LaneChangeVehicle.kernel_parameters).
_A, _B, _M, _IZ, _LOAD_F, _LOAD_R, _N, _CR, _UNIT, _ARHO, _DRIVE_F, _DRIVE_R = range(12)
_PAIR, _TRIPLE = nt.UniTuple(F8, 2), nt.UniTuple(F8, 3)


@kernel(_PAIR(VEC, F8, VEC), inline=True)
def bicycle_slip_angles(x, delta, p):
    """(alpha_f, alpha_r), rad (eqs 2.85-2.86 in the frame of 2.83); NaN for U = 0."""
    U, V, r = x[3], x[4], x[5]
    if U == 0.0:
        return np.nan, np.nan
    return delta + math.atan((V + p[_A] * r) / U), math.atan((V - p[_B] * r) / U)


@kernel(_PAIR(VEC, F8, VEC), inline=True)
def bicycle_tire_forces(x, delta, p):
    """(F_f, F_r), N, positive toward the body's left (eqs 2.89-2.92); NaN for U = 0."""
    if x[3] == 0.0:
        return np.nan, np.nan  # here: the tire law would map a NaN slip angle to 0 N
    alpha_f, alpha_r = bicycle_slip_angles(x, delta, p)
    n, C_r, unit = p[_N], p[_CR], p[_UNIT]
    return (
        axle_force(alpha_f, p[_LOAD_F], n, C_r, unit),
        axle_force(alpha_r, p[_LOAD_R], n, C_r, unit),
    )


@kernel(_TRIPLE(VEC, F8, VEC), inline=True)
def bicycle_body_forces(x, delta, p):
    """(F_x, F_y, M_z): the net force along and across the body, N, and the yaw moment
    about the centre of gravity, N m, that eq. 2.84 applies (tires, drive, drag)::

        F_x = -A_rho U|U| + T_f/R_f + T_r/R_r + delta F_f
        F_y = F_f + F_r - delta T_f/R_f
        M_z = a (F_f - delta T_f/R_f) - b F_r

    (the front wheel, steered by delta toward -y_E, carries its side force F_f and the
    drive force T_f/R_f; small-angle products as printed)."""
    U = x[3]
    F_f, F_r = bicycle_tire_forces(x, delta, p)
    drive_f = p[_DRIVE_F]
    drive_r = p[_DRIVE_R]
    F_x = -p[_ARHO] * U * abs(U) + drive_f + drive_r + delta * F_f
    F_y = F_f + F_r - delta * drive_f
    M_z = p[_A] * (F_f - delta * drive_f) - p[_B] * F_r
    return F_x, F_y, M_z


@kernel(RATES)
def bicycle_rates(t, x, u, d, p, out):
    """Eqs 2.83-2.84: x' of the bicycle model at steering angle u[0]; p: the vehicle's
    constants (:meth:`LaneChangeVehicle.kernel_parameters`). NaN where U = 0 (the slip
    angles divide by U)."""
    delta = u[0]
    theta, U, V, r = x[2], x[3], x[4], x[5]
    if U == 0.0:
        for i in range(6):
            out[i] = np.nan
        return
    F_x, F_y, M_z = bicycle_body_forces(x, delta, p)
    c, s = math.cos(theta), math.sin(theta)
    out[0] = U * c - V * s
    out[1] = U * s + V * c
    out[2] = r
    out[3] = V * r + F_x / p[_M]
    out[4] = -U * r + F_y / p[_M]
    out[5] = M_z / p[_IZ]


@kernel(HOLD)
def bicycle_hold(t, x, u, d, p, rates_at, rows, substeps, h, work, x_next):
    """RK4 across a hold interval (``osmc.kernels.rk4``), ``bicycle_rates`` inlined."""
    rk4(bicycle_rates, t, x, u, d, p, substeps, h, work, x_next)


@kernel(MAP)
def lateral_state_map(x, p, out):
    """(y_E, eta) of the bicycle state, eta = U sin(theta_r) + V cos(theta_r); no p."""
    theta = x[2]
    out[0] = x[1]
    out[1] = x[3] * math.sin(theta) + x[4] * math.cos(theta)


@kernel(DOMAIN)
def bicycle_domain(x, p):
    """0 for U > 0, else 1 (a NaN U too): the slip angles divide by U; no p."""
    return 0 if x[3] > 0.0 else 1


_NO_P = vector([])


def _state(x: Sequence[float]) -> np.ndarray:
    """x as the kernels' vector, refused (ValueError) unless it has the 6 states."""
    xv = vector(x)
    if xv.shape[0] != 6:
        raise ValueError(f"x must have the 6 states (x_E, y_E, theta_r, U, V, r), got {len(xv)}")
    return xv


@dataclass(frozen=True)
class LaneChangeVehicle(ContinuousPlant):
    """The nonlinear bicycle model of eqs 2.83-2.92 (frame and decisions: module docstring).

    Attributes:
        params: the vehicle's constants.
        U_nominal: the operating speed Ū, m/s (30 m/s, l. 2634).
        T_f: the front drive torque held during the run, N m; ``None`` (the default) holds
            it at the linearisation's T_f = R_f A_rho Ū^2 (l. 2608), which balances the
            drag at Ū. The rear torque is T_r = 0 (l. 2608).
    """

    params: VehicleParameters = field(default_factory=VehicleParameters)
    U_nominal: float = 30.0  # l. 2634
    T_f: float | None = None

    state_names = ("x_E", "y_E", "theta_r", "U", "V", "r")
    input_names = ("delta",)
    disturbance_names = ()

    def __post_init__(self) -> None:
        if not (math.isfinite(self.U_nominal) and self.U_nominal > 0.0):
            raise ValueError(f"U_nominal must be > 0 m/s, got {self.U_nominal!r}")
        if self.T_f is not None and not math.isfinite(self.T_f):
            raise ValueError(f"T_f must be finite or None, got {self.T_f!r}")
        # The kernels' parameters, made once (an attribute, not a field: not compared,
        # shown or logged).
        object.__setattr__(self, "_p", self.kernel_parameters())

    @property
    def front_torque(self) -> float:
        """The front drive torque during the run, N m (default R_f A_rho Ū^2)."""
        if self.T_f is not None:
            return float(self.T_f)
        return self.nominal_front_torque

    @property
    def nominal_front_torque(self) -> float:
        """T_f = R_f A_rho Ū^2, N m: the drive torque of the operating point (l. 2608)."""
        p = self.params
        return p.R_f * p.A_rho * self.U_nominal**2

    @property
    def rear_torque(self) -> float:
        """T_r = 0, N m (no rear braking, l. 2608)."""
        return 0.0

    def kernel_parameters(self) -> np.ndarray:
        """p of the kernels (``bicycle_rates`` and its parts): a, b, m, I_z, the axle loads
        F_nf and F_nr, the tires per axle n, C_r, the slip unit per rad, A_rho and the
        drive forces T_f/R_f and T_r/R_r."""
        p = self.params
        return vector(
            [
                *(p.a, p.b, p.m, p.I_z, p.front_load, p.rear_load),
                *(float(p.tires_per_axle), p.C_r, _SLIP_UNITS[p.slip_unit], p.A_rho),
                *(self.front_torque / p.R_f, self.rear_torque / p.R_r),
            ]
        )

    def operating_point(self) -> np.ndarray:
        """The state of the linearisation: straight running at Ū from the origin (with the
        nominal T_f it is a relative equilibrium: only x_E changes)."""
        return np.array([0.0, 0.0, 0.0, self.U_nominal, 0.0, 0.0])

    def slip_angles(self, x: Sequence[float], delta: float) -> tuple[float, float]:
        """(alpha_f, alpha_r), rad (eqs 2.85-2.86 in the frame of 2.83)."""
        return entry(bicycle_slip_angles)(_state(x), float(delta), self._p)

    def compiled_rates(self) -> RatesKernel:
        return RatesKernel(bicycle_rates, self._p, bicycle_hold)

    def rates(self, t: float, x: Sequence[float], u: Sequence[float], d: Sequence[float]):
        """x' (eqs 2.83-2.84, kernel ``bicycle_rates``) as a tuple of floats; NaN for U = 0."""
        uv = vector(u)
        if uv.shape[0] != 1:
            raise ValueError(f"u must be (delta,), got {list(u)!r}")
        out = np.empty(6)
        entry(bicycle_rates)(float(t), _state(x), uv, vector(d), self._p, out)
        return tuple(out.tolist())

    def lateral_state(self, x: Sequence[float]) -> tuple[float, float]:
        """(y_E, eta) with eta = y_E' = U sin(theta_r) + V cos(theta_r): the state of the
        nominal lateral model, in Python floats (kernel ``lateral_state_map``)."""
        out = np.empty(2)
        entry(lateral_state_map)(_state(x), _NO_P, out)
        return out[0].item(), out[1].item()

    def lateral_measurement(self) -> Terms:
        """:meth:`lateral_state` as a compiled map (``lateral_state_map``, no parameters, 2
        values), for a law that reads (y_E, eta) (``ObservedStateController``)."""
        return Terms(lateral_state_map, (), 2)

    def lateral_acceleration(self, x: Sequence[float], delta: float) -> float:
        """eta' = U' sin(theta_r) + V' cos(theta_r) + (U cos(theta_r) - V sin(theta_r)) r, m/s^2."""
        dx = self.rates(0.0, x, (delta,), ())
        theta, U, V, r = x[2], x[3], x[4], x[5]
        c, s = math.cos(theta), math.sin(theta)
        return dx[3] * s + dx[4] * c + (U * c - V * s) * r

    def compiled_domain(self) -> DomainKernel:
        """The test of ``domain_violation`` as the kernel ``bicycle_domain``."""
        return DomainKernel(bicycle_domain, _NO_P)

    def domain_violation(self, x: np.ndarray) -> str | None:
        """U > 0 (kernel ``bicycle_domain``), else the message."""
        if entry(bicycle_domain)(_state(x), _NO_P) == 0:
            return None
        return f"longitudinal velocity U = {float(x[3])!r} m/s <= 0 (the slip angles divide by U)"


@dataclass(frozen=True)
class NominalLateralModel(LinearPlant):
    """y_E' = eta, eta' = a_y y_E + a_eta eta + b_v delta + xi (eqs 2.95-2.96).

    Attributes:
        a_y: 1/s^2; a_eta: 1/s; b_v: m/s^2 per rad of steering; U_nominal: the operating
            speed they were derived at, m/s. Build it with :func:`nominal_lateral_model`.
    States y_E (m), eta (m/s); input delta (rad); disturbance xi (m/s^2, the lumped
    nonlinearity of eq. 2.96, entering eta' directly).
    """

    a_y: float
    a_eta: float
    b_v: float
    U_nominal: float

    state_names = ("y_E", "eta")
    input_names = ("delta",)
    disturbance_names = ("xi",)

    def matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        A = np.array([[0.0, 1.0], [self.a_y, self.a_eta]])
        B = np.array([[0.0], [self.b_v]])
        E = np.array([[0.0], [1.0]])
        return A, B, E


def nominal_lateral_model(vehicle: LaneChangeVehicle) -> NominalLateralModel:
    """Linearise ``vehicle`` at its operating point (module docstring, last paragraph).

    a_eta = d eta'/dV = -(C_f + C_r)/(m Ū), b_v = d eta'/d delta = -(C_f + T_f/R_f)/m,
    a_y = d eta'/d y_E = 0, with C_f, C_r the cornering stiffnesses of the tire law at the
    axle loads of eqs 2.90/2.92.
    """
    p = vehicle.params
    U = vehicle.U_nominal
    c_f = p.cornering_stiffness(p.front_load)
    c_r = p.cornering_stiffness(p.rear_load)
    # eta' does not depend on y_E: a_y = 0 (printed, l. 2638).
    a_eta = -(c_f + c_r) / (p.m * U)
    b_v = -(c_f + vehicle.nominal_front_torque / p.R_f) / p.m
    return NominalLateralModel(a_y=0.0, a_eta=a_eta, b_v=b_v, U_nominal=U)


@dataclass(frozen=True)
class TireScaleFit:
    """C_r recovered from the printed a_eta and b_v under one reading of the tire law.

    Attributes:
        slip_unit, tires_per_axle: the reading (:class:`VehicleParameters`).
        from_a_eta, from_b_v: the roots of a_eta(C_r) = printed and b_v(C_r) = printed.
        a_eta_interval, b_v_interval: the C_r for which each coefficient rounds to its
            printed digits (printed +- half a unit of the last digit).
        joint_interval: their intersection, or ``None`` when no single C_r reproduces both.
        a_eta_residual: a_eta(from_b_v) - printed a_eta; b_v_residual: b_v(from_a_eta) -
            printed b_v (what the other coefficient misses by).
        least_squares: the C_r minimising the two residuals in units of their half-units.
    """

    slip_unit: str
    tires_per_axle: int
    from_a_eta: float
    from_b_v: float
    a_eta_interval: tuple[float, float]
    b_v_interval: tuple[float, float]
    joint_interval: tuple[float, float] | None
    a_eta_residual: float
    b_v_residual: float
    least_squares: float


def _half_unit(printed: str) -> float:
    """Half a unit in the last digit of a printed number ('-63.389' -> 5e-4)."""
    exponent = Decimal(printed.strip()).as_tuple().exponent
    if not isinstance(exponent, int):
        raise ValueError(f"not a finite printed number: {printed!r}")
    return 0.5 * 10.0**exponent


def fit_tire_scale(
    printed_a_eta: str,
    printed_b_v: str,
    *,
    vehicle: LaneChangeVehicle | None = None,
    slip_unit: str = "deg",
    tires_per_axle: int = 2,
    bracket: tuple[float, float] = (1e-6, 1e4),
) -> TireScaleFit:
    """Root-find C_r so that the linearisation reproduces the printed a_eta and b_v.

    Args:
        printed_a_eta, printed_b_v: the printed values as text ('-3.7471', '-63.389').
        vehicle: the vehicle whose other constants are used (default: Table 2.4).
        slip_unit, tires_per_axle: the reading of the tire law to try.
        bracket: C_r search interval (per slip unit).
    """
    vehicle = LaneChangeVehicle() if vehicle is None else vehicle
    base = replace(vehicle.params, slip_unit=slip_unit, tires_per_axle=tires_per_axle)

    def coefficients(cr: float) -> tuple[float, float]:
        model = nominal_lateral_model(replace(vehicle, params=replace(base, C_r=cr)))
        return model.a_eta, model.b_v

    def root(index: int, target: float) -> float:
        return float(
            scipy.optimize.brentq(
                lambda cr: coefficients(cr)[index] - target, *bracket, xtol=1e-15, rtol=1e-15
            )
        )

    out = []
    for index, text in ((0, printed_a_eta), (1, printed_b_v)):
        value, half = float(text), _half_unit(text)
        ends = sorted((root(index, value - half), root(index, value + half)))
        out.append((root(index, value), (ends[0], ends[1]), value, half))
    (cr_a, int_a, a_p, a_half), (cr_b, int_b, b_p, b_half) = out
    lo, hi = max(int_a[0], int_b[0]), min(int_a[1], int_b[1])
    # Both coefficients are affine in C_r: weighted least squares in closed form.
    s_a = (coefficients(2.0)[0] - coefficients(1.0)[0]) / a_half
    s_b = (coefficients(2.0)[1] - coefficients(1.0)[1]) / b_half
    lsq = (s_a * s_a * cr_a + s_b * s_b * cr_b) / (s_a * s_a + s_b * s_b)
    return TireScaleFit(
        slip_unit=slip_unit,
        tires_per_axle=tires_per_axle,
        from_a_eta=cr_a,
        from_b_v=cr_b,
        a_eta_interval=int_a,
        b_v_interval=int_b,
        joint_interval=(lo, hi) if lo <= hi else None,
        a_eta_residual=coefficients(cr_b)[0] - a_p,
        b_v_residual=coefficients(cr_a)[1] - b_p,
        least_squares=float(lsq),
    )
