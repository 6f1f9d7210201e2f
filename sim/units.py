"""The unit of every signal, per model stem (the twin's folder name).

Each scenario declares the units of its signals (``Scenario.units``: the reduced model's
own units, as the ``osmc.systems`` docstrings and ``models/<stem>/README.md`` give them);
:func:`units` gathers them by model stem for the report's axis labels, the overlays and the
MCAP schemas' field descriptions. "-" marks a dimensionless or normalised quantity.
"""

from __future__ import annotations

__all__ = ["REDUCED_ONLY", "units"]

# Examples of the dissertation that have a reduced model and no MuJoCo twin (no scenario):
# §4.3.4's abstract discrete-time system (eq. 4.87) has no physical units.
REDUCED_ONLY: dict[str, dict[str, str]] = {
    "discrete_second_order": {"x1": "-", "x2": "-", "u": "-", "s": "-", "delta": "-"},
}


def units(model: str) -> dict[str, str]:
    """The unit of each signal of the model stem ``model``: the union of the ``units`` its
    registered scenarios declare (a ValueError where two of them disagree), or
    :data:`REDUCED_ONLY`'s table; ``{}`` for a stem nothing declares."""
    if model in REDUCED_ONLY:
        return dict(REDUCED_ONLY[model])
    from sim.scenarios import all_scenarios

    out: dict[str, str] = {}
    for sc in all_scenarios():
        if sc.model != model:
            continue
        for name, unit in sc.units.items():
            if out.setdefault(name, unit) != unit:
                raise ValueError(
                    f"scenarios of model {model!r} give {name!r} two units: "
                    f"{out[name]!r} and {unit!r} ({sc.name})"
                )
    return out
