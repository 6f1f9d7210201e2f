"""What separates the wheeled car (models/car) from eq. 5.36, the kinematic car the §5.3.3
laws are designed on, measured (``python -m sim.study.car_twin`` prints it all;
models/car/README.md explains it):

- :func:`steady_turn`: the car rolled open loop at constant speed and steering, against
  the circle of radius l / tan(phi) of eq. 5.36 (radius error, lateral slip vs speed);
- :func:`kinematic_with_drive`: eq. 5.36 with the twin's drive dynamics (the velocity
  servo's time constant and torque-limited acceleration) and steering limits, which
  separates the actuator dynamics from the slip in a closed-loop comparison;
- :func:`replay_through_5_36`: eq. 5.36 driven by the twin's *measured* rear-axle speed and
  steering angle, whose difference from the twin's pose is the slip alone.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from osmc.parameters import defaults
from osmc.published import ch5_dubins_car as ch5
from osmc.rollout import Rollout
from sim.adapters.car import CarAdapter, drive_response
from sim.models import load_model

__all__ = [
    "Replay",
    "SteadyTurn",
    "kinematic_with_drive",
    "lateral_speed",
    "main",
    "replay_through_5_36",
    "steady_turn",
]


# ---------------------------------------------------------------- open-loop steady turn
@dataclass(frozen=True)
class SteadyTurn:
    """The car rolled open loop at rear-axle speed ``v1`` and steering ``phi`` from the
    no-slip rolling state (every length m, angle rad, speed m/s).

    Attributes:
        t, x: the twin's times and reduced states (N+1 rows).
        x_kinematic: the circle of eq. 5.36 from the same start (the same rows).
        radius: the path's radius of curvature over the second half: the mean speed of the
            rear-axle midpoint over the mean yaw rate (the path of a body moving at constant
            body-frame velocity and yaw rate is a circle of exactly that radius).
        radius_kinematic: l / tan(phi) (signed like phi).
        lateral_speed: the mean lateral velocity of the rear-axle midpoint over the second
            half (body frame, + to the left): the tyres' steady slip.
        centripetal_acceleration: v1^2 tan(phi) / l.
    """

    v1: float
    phi: float
    t: np.ndarray
    x: np.ndarray
    x_kinematic: np.ndarray
    radius: float
    radius_kinematic: float
    lateral_speed: float
    centripetal_acceleration: float

    @property
    def radius_error(self) -> float:
        """(radius - l / tan(phi)) / (l / tan(phi)), with the radii as magnitudes."""
        return (self.radius - abs(self.radius_kinematic)) / abs(self.radius_kinematic)

    @property
    def position_error(self) -> np.ndarray:
        """|(x, y) - (x, y)_kinematic| at each sample, m."""
        return np.hypot(*(self.x[:, :2] - self.x_kinematic[:, :2]).T)

    @property
    def heading_error(self) -> np.ndarray:
        """|theta - theta_kinematic| at each sample (wrapped to [0, pi]), rad."""
        d = self.x[:, 2] - self.x_kinematic[:, 2]
        return np.abs(np.angle(np.exp(1j * d)))


def lateral_speed(x: np.ndarray, qvel: np.ndarray) -> np.ndarray:
    """The lateral velocity (m/s, + to the car's left) of the rear-axle midpoint, from the
    reduced states ``x`` (heading in column 2) and the free joint's world-frame linear
    velocity ``qvel[:, 0:2]``."""
    th = x[:, 2]
    return -np.sin(th) * qvel[:, 0] + np.cos(th) * qvel[:, 1]


def _forward_speed(x: np.ndarray, qvel: np.ndarray) -> np.ndarray:
    th = x[:, 2]
    return np.cos(th) * qvel[:, 0] + np.sin(th) * qvel[:, 1]


def steady_turn(
    v1: float, phi: float, *, duration: float = 4.0, model: mujoco.MjModel | None = None
) -> SteadyTurn:
    """Roll the twin open loop: start in the no-slip rolling state of eq. 5.36 at the
    origin with heading 0, hold drive = v1 / r and steering rate 0 for ``duration`` s."""
    model = load_model("car") if model is None else model
    adapter = CarAdapter(model)
    l = CarAdapter.reduced_plant(model).parameters.wheelbase
    data = mujoco.MjData(model)
    x0 = [0.0, 0.0, 0.0, float(phi)]
    adapter.set_rolling_state(data, x0, v1, 0.0)
    mujoco.mj_forward(model, data)
    adapter.apply(data, [v1, 0.0], [0.0, 0.0])
    h = float(model.opt.timestep)
    n = round(duration / h)
    x = np.empty((n + 1, 4))
    qvel = np.empty((n + 1, model.nv))
    x[0], qvel[0] = adapter.state(data), data.qvel
    for k in range(n):
        mujoco.mj_step(model, data)
        x[k + 1], qvel[k + 1] = adapter.state(data), data.qvel
    t = h * np.arange(n + 1)
    radius_k = l / math.tan(phi)
    heading = v1 / radius_k * t
    xk = np.column_stack(
        [
            radius_k * np.sin(heading),
            radius_k * (1.0 - np.cos(heading)),
            heading,
            np.full_like(t, phi),
        ]
    )
    half = slice(n // 2, None)
    speed = float(np.mean(np.hypot(qvel[half, 0], qvel[half, 1])))
    yaw_rate = float(np.unwrap(x[half, 2])[-1] - x[n // 2, 2]) / float(t[-1] - t[n // 2])
    return SteadyTurn(
        v1=float(v1),
        phi=float(phi),
        t=t,
        x=x,
        x_kinematic=xk,
        radius=abs(speed / yaw_rate),
        radius_kinematic=float(radius_k),
        lateral_speed=float(np.mean(lateral_speed(x[half], qvel[half]))),
        centripetal_acceleration=float(v1 * v1 * math.tan(phi) / l),
    )


# ------------------------------------------------- eq. 5.36 with the twin's drive dynamics
def kinematic_with_drive(
    variant: str, model: mujoco.MjModel | None = None, *, duration: float = ch5.DURATION
) -> Rollout:
    """The §5.3.3 closed loop on eq. 5.36 with the twin's actuators in place of ideal ones.

    The rear-axle speed v follows the commanded v1 through the drive's velocity servo,
    v' = clip((v1 - v) / tau, +-a_max) (tau and a_max from :func:`drive_response`, v1
    clipped to the drive's ctrlrange); the steering keeps phi' = v2 with v2 clipped to the
    steering's ctrlrange and phi to its actrange. Integrated like MuJoCo (semi-implicit
    Euler at the model's timestep, the control held over each 1 ms period); starts at rest.
    The rollout has one row per physics step and the same names as both backends'; its
    ``u`` holds the law's commands before the clipping.
    """
    model = load_model("car") if model is None else model
    plant = CarAdapter.reduced_plant(model)
    l = plant.parameters.wheelbase
    drive = drive_response(model)
    steer = model.actuator("steer_angle").id
    v2_max = float(model.actuator_ctrlrange[steer, 1])
    phi_max = float(model.actuator_actrange[steer, 1])
    h = float(model.opt.timestep)
    n_sub = round(ch5.CONTROL_DT / h)
    n_ctrl = round(duration / ch5.CONTROL_DT)
    controller = ch5.controller_factory(variant, plant, defaults(ch5.parameters(variant)))()
    x = [float(v) for v in ch5.X0]
    controller.reset(x, 0.0)
    speed = 0.0
    rows, u_rows, g_rows = [list(x)], [], []
    for k in range(n_ctrl):
        u, diag = controller(k * ch5.CONTROL_DT, x)
        v1 = min(max(u[0], -drive.max_speed), drive.max_speed)
        v2 = min(max(u[1], -v2_max), v2_max)
        for _ in range(n_sub):
            accel = (v1 - speed) / drive.time_constant
            speed += h * min(max(accel, -drive.max_acceleration), drive.max_acceleration)
            phi = min(max(x[3] + h * v2, -phi_max), phi_max)
            theta = x[2] + h * speed * math.tan(phi) / l
            x = [
                x[0] + h * speed * math.cos(theta),
                x[1] + h * speed * math.sin(theta),
                theta,
                phi,
            ]
            rows.append(x)
            u_rows.append(u)
            g_rows.append(diag)
    n = len(u_rows)
    return Rollout(
        t=h * np.arange(n + 1),
        x=np.array(rows),
        u=np.array(u_rows),
        d=np.zeros((n, len(plant.disturbance_names))),
        diagnostics=np.array(g_rows),
        state_names=plant.state_names,
        input_names=plant.input_names,
        disturbance_names=plant.disturbance_names,
        diagnostic_names=controller.diagnostic_names,
        metadata={"backend": "kinematic-with-drive", "variant": variant},
    )


# ------------------------------------------------------------- replay of measured inputs
@dataclass(frozen=True)
class Replay:
    """Eq. 5.36 driven by a MuJoCo rollout's measured rear-axle speed and steering angle.

    Attributes:
        x: the replayed states (same rows as the rollout; phi is the measured one).
        forward_speed, lateral_speed: the rear-axle midpoint's measured velocity along and
            across the heading, m/s (N+1 rows).
        heading_budget: eps * integral |v tan(phi) / l| dt up to each row, rad: the heading
            error the Ackermann linkage's curvature error ``eps`` allows.
        position_budget: integral (|v| heading_budget + |lateral speed|) dt, m.
    """

    x: np.ndarray
    forward_speed: np.ndarray
    lateral_speed: np.ndarray
    heading_budget: np.ndarray
    position_budget: np.ndarray


def replay_through_5_36(rollout: Rollout, model: mujoco.MjModel, curvature_error: float) -> Replay:
    """Integrate eq. 5.36 with the rollout's measured forward speed and steering angle, the
    way MuJoCo integrates (semi-implicit Euler: each step uses the step's end velocity)."""
    l = CarAdapter.reduced_plant(model).parameters.wheelbase
    qvel = np.asarray(rollout.channels["qvel"])
    x = np.asarray(rollout.x)
    v = _forward_speed(x, qvel)
    v_lat = lateral_speed(x, qvel)
    h = float(rollout.t[1] - rollout.t[0])
    out = np.empty_like(x)
    out[0] = x[0]
    rate = v * np.tan(x[:, 3]) / l
    for k in range(len(x) - 1):
        theta = out[k, 2] + h * rate[k + 1]
        out[k + 1] = (
            out[k, 0] + h * v[k + 1] * math.cos(theta),
            out[k, 1] + h * v[k + 1] * math.sin(theta),
            theta,
            x[k + 1, 3],
        )
    heading_budget = curvature_error * h * np.cumsum(np.abs(rate))
    position_budget = h * np.cumsum(np.abs(v) * heading_budget + np.abs(v_lat))
    return Replay(out, v, v_lat, heading_budget, position_budget)


def main() -> None:  # pragma: no cover - a report, exercised by the tests' pieces
    from sim.comparison import compare
    from sim.runner import prepare, run
    from sim.scenarios import names

    print("steady turns (open loop, 4 s from the rolling state)")
    print(" phi   v1   a_c   radius err   lateral slip   slip / (a_c h)")
    model = load_model("car")
    h = float(model.opt.timestep)
    for phi in (0.1, 0.3, 0.5):
        for v1 in (0.25, 0.5, 1.0, 2.0, 4.0, 6.0):
            s = steady_turn(v1, phi, model=model)
            a = s.centripetal_acceleration
            print(
                f" {phi:.1f} {v1:5.2f} {a:6.2f} {s.radius_error:+.2e} {s.lateral_speed:+.2e} "
                f"{-s.lateral_speed / (a * h):8.3f}"
            )
    for name in names("dubins-car"):
        p = prepare(name)
        m, a = run(p, "mujoco"), run(p, "analytic")
        k = kinematic_with_drive(name.split("/")[1].replace("-", "_"), p.model)
        print(name, "final mujoco", np.round(m.x[-1], 4), "analytic", np.round(a.x[-1], 4))
        for label, other in (("analytic", a), ("5.36 + drive", k)):
            c = compare(m, other, thresholds=1e9)
            print(
                f"  vs {label}: "
                + ", ".join(
                    f"{s} max {c[s].max_abs:.3g} final {c[s].final:.3g}" for s in a.state_names
                )
            )
        v_lat = np.abs(lateral_speed(m.x, m.channels["qvel"]))
        print(f"  lateral slip: max {np.max(v_lat):.3g} m/s, integral {h * np.sum(v_lat):.3g} m")


if __name__ == "__main__":  # pragma: no cover
    main()
