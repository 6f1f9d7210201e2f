"""Reading physical parameters off a compiled MjModel (the one source of truth)."""

from __future__ import annotations

import mujoco
import numpy as np

__all__ = ["axis_inertia", "com_offset_from_axis", "quat_to_matrix"]


def quat_to_matrix(quat) -> np.ndarray:
    """Rotation matrix of a unit quaternion (w, x, y, z), MuJoCo's order."""
    mat = np.zeros(9)
    mujoco.mju_quat2Mat(mat, np.asarray(quat, dtype=float))
    return mat.reshape(3, 3)


def axis_inertia(model: mujoco.MjModel, body: str, joint: str) -> float:
    """Moment of inertia (kg m^2) of ``body`` about the axis of hinge ``joint`` (a joint
    of that body), by the parallel-axis theorem from the compiled principal inertia."""
    b, j = model.body(body), model.joint(joint)
    axis = np.asarray(model.jnt_axis[j.id], dtype=float)
    R = quat_to_matrix(model.body_iquat[b.id])
    I_com = R @ np.diag(model.body_inertia[b.id]) @ R.T
    about_com = float(axis @ I_com @ axis)
    return about_com + float(b.mass[0]) * com_offset_from_axis(model, body, joint) ** 2


def com_offset_from_axis(model: mujoco.MjModel, body: str, joint: str) -> float:
    """Distance (m) from the centre of mass of ``body`` to the axis line of ``joint``."""
    b, j = model.body(body), model.joint(joint)
    axis = np.asarray(model.jnt_axis[j.id], dtype=float)
    r = np.asarray(model.body_ipos[b.id], dtype=float) - np.asarray(model.jnt_pos[j.id])
    return float(np.linalg.norm(r - (r @ axis) * axis))
