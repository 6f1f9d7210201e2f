"""The dissertation's tables and figures of Chapters 2-5, in its order, with their captions
(the list of figures and tables of the reference text, l. 1262-7045).

A figure that is a drawing (a block diagram, a vehicle sketch) has ``data=False``: there is
nothing to recompute, and the report says so. Every other item is matched to our figure
(:data:`sim.report.figures.FIGURES`, by number) and to the published entries whose keys
start with its id (``fig2.3.``, ``table2.1.``).
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["CATALOGUE", "Item"]


@dataclass(frozen=True)
class Item:
    id: str  # "fig2.3", "table2.1"
    caption: str
    line: int  # line of the caption in the reference text
    data: bool = True  # False: a drawing, nothing to recompute
    note: str = ""  # what stands for "our version" when it is problem data, not a result

    @property
    def kind(self) -> str:
        return "Figure" if self.id.startswith("fig") else "Table"

    @property
    def number(self) -> str:
        return self.id.removeprefix("fig").removeprefix("table")

    @property
    def chapter(self) -> int:
        return int(self.number.split(".")[0])


CATALOGUE: tuple[Item, ...] = (
    Item("fig2.1", "Saturation function sigma_epsilon(s)", 1262, data=False),
    Item("table2.1", "OSMC parameters for LQR problem", 1908),
    Item("fig2.2", "One realization of the white noise", 1963),
    Item("fig2.3", "The simulation results of the optimal control", 2014),
    Item("fig2.4", "The simulation results of the conventional sliding mode control", 2061),
    Item("fig2.5", "The simulation results of the optimal sliding mode control", 2087),
    Item("fig2.6", "Comparison of three controls", 2104),
    Item("table2.2", "I1", 2149),
    Item("table2.3", "I2", 2196),
    Item("fig2.7", "Lane change maneuver", 2510, data=False),
    Item("fig2.8", "Bicycle model of the automotive vehicle", 2546, data=False),
    Item("table2.4", "Numerical values of the automotive vehicle model", 2632),
    Item("fig2.9", "Time responses of cross range yE(t) and cross range velocity eta(t)", 2663),
    Item("fig2.10", "Time response of the longitudinal velocity U(t)", 2688),
    Item("fig2.11", "Trajectory of the automatic steering controlled vehicle: xE vs. yE", 2708),
    Item("fig3.1", "An inverted pendulum", 3692, data=False),
    Item(
        "table3.1",
        "Parameter values for the inverted pendulum",
        3700,
        note="Problem data, typed into `osmc/systems/inverted_pendulum.py` with their line; "
        "the MJCF twin's values are read back from the compiled model and asserted equal "
        "(m g l / J = 10 s^-2, beta / J = 10 s^-1: "
        "`tests/sim/test_exact_twins.py::test_parameters_read_from_mjcf_are_the_dissertations`).",
    ),
    Item("fig3.2", "The exogenous disturbance", 3726),
    Item("fig3.3", "Response of x1(t) using HJB equation approach", 3869),
    Item("fig3.4", "Response of x2(t) using HJB equation approach", 3895),
    Item("fig3.5", "Response of s(t) using HJB equation approach", 3924),
    Item("fig3.6", "Control input u(t) using HJB equation approach", 3940),
    Item("fig3.7", "Response of x1(t) using CLF approach", 4010),
    Item("fig3.8", "Response of x2(t) using CLF approach", 4060),
    Item("fig3.9", "Response of s(t) using CLF approach", 4088),
    Item("fig3.10", "Control input u(t) using CLF approach", 4113),
    Item("fig3.11", "Response of x1(t) using SDRE approach", 4162),
    Item("fig3.12", "Response of x2(t) using SDRE approach", 4188),
    Item("fig3.13", "Response of s(t) using SDRE approach", 4217),
    Item("fig3.14", "Control input u(t) using SDRE approach", 4235),
    Item("fig3.15", "Responses of x1(t) of three approaches", 4258),
    Item("table4.1", "ODSMC controllers' parameters", 4712),
    Item("fig4.1", "Response of the system state x using Controller 1 when T = 0.05", 4741),
    Item("fig4.2", "Response of the switching function s using Controller 1 (T = 0.05)", 4765),
    Item("fig4.3", "Control input of Controller 1 when T = 0.05", 4790),
    Item("fig4.4", "Response of the system state x using Controller 2 when T = 0.05", 4819),
    Item("fig4.5", "Response of the switching function s using Controller 2 (T = 0.05)", 4842),
    Item("fig4.6", "Control input of Controller 2 when T = 0.05", 4868),
    Item("fig4.7", "Response of the system state x using Controller 3 when T = 0.01", 4890),
    Item("fig4.8", "Response of the switching function s using Controller 3 (T = 0.01)", 4906),
    Item("fig4.9", "Control input of Controller 3 when T = 0.01", 4931),
    Item("fig4.10", "Response of the system state x", 5522),
    Item("fig4.11", "|s_k| and delta_k(x_k)", 5560),
    Item("fig4.12", "Control input u_k", 5583),
    Item("fig5.1", "The block diagram of the underactuated system", 5747, data=False),
    Item("fig5.2", "The TORA system configuration", 6113, data=False),
    Item("table5.1", "Parameters and initial conditions of the TORA system", 6149),
    Item("table5.2", "Parameters of the controller for the TORA system", 6194),
    Item("fig5.3", "The response of position z1 and angle theta1", 6217),
    Item("fig5.4", "The control input v", 6256),
    Item("fig5.5", "A quadrotor configuration", 6290, data=False),
    Item(
        "table5.3",
        "Parameters and initial conditions of the quadrotor",
        6510,
        note="Problem data, typed into `osmc/systems/quadrotor.py` with their line; the MJCF "
        "twin's mass, inertias and arm are read back from the compiled model and asserted "
        "equal (`tests/sim/test_quadrotor_twin.py::"
        "test_parameters_read_from_the_model_equal_table_5_3`).",
    ),
    Item("table5.4", "Parameters of the controllers for the quadrotor", 6524),
    Item("fig5.6", "Position outputs x, y, z", 6574),
    Item("fig5.7", "Angle outputs theta, psi, phi", 6616),
    Item("fig5.8", "Control inputs F1, F2, F3, F4", 6648),
    Item("fig5.9", "Rate bounded control u1 and its reference u1d", 6665),
    Item("fig5.10", "Dubin's car", 6746, data=False),
    Item("table5.5", "Controller parameters", 6932),
    Item("fig5.11", "Time evolution of x(t), y(t), theta(t), phi(t)", 6986),
    Item(
        "fig5.12", "Time evolution of the forward velocity control v1(t) and steering v2(t)", 7007
    ),
    Item("fig5.13", "The x-y trajectory of the Dubin's car", 7026),
    Item("fig5.14", "Time evolution of the two switching functions s1(t) and s2(t)", 7045),
)
