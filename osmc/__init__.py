"""osmc: reduced models, design procedures and control laws of optimal sliding-mode control.

Pure mathematics (numpy and scipy only; this package never imports mujoco). The layers:

- ``osmc.systems``: one module per plant (the dissertation's reduced models).
- ``osmc.design``: design procedures, each a function from a plant and weights to a frozen
  result (gains, Riccati solutions, sliding-surface coefficients).
- ``osmc.controllers``: control laws built from design results, sharing one interface
  (:class:`osmc.controllers.base.Controller`).
- ``osmc.simulate``: the analytic backend (the reduced model integrated with the control
  held over each control period), returning :class:`osmc.rollout.Rollout`.
- ``osmc.disturbances`` and ``osmc.metrics``: seeded disturbance generators and the cost
  functionals / observables the dissertation reports.
- ``osmc.published``: every number the dissertation prints, recomputed and judged.

Units are SI and angles radians everywhere, except TORA, which the dissertation states in
normalised units (eq. 5.17).
"""

__version__ = "0.1.0"
