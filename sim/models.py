"""Loading the MJCF twins in ``models/<stem>/`` by stem, with errors that name the file."""

from __future__ import annotations

from pathlib import Path

import mujoco

__all__ = ["MODELS_DIR", "load_model", "model_path", "model_stems"]

MODELS_DIR = Path(__file__).resolve().parent.parent / "models"


def model_stems() -> tuple[str, ...]:
    """Every model folder holding ``<stem>/<stem>.xml``."""
    return tuple(sorted(p.name for p in MODELS_DIR.iterdir() if (p / f"{p.name}.xml").is_file()))


def model_path(stem: str, *, scene: bool = False) -> Path:
    stems = model_stems()
    if stem not in stems:
        raise KeyError(f"unknown model {stem!r}; valid models: {', '.join(stems)}")
    return MODELS_DIR / stem / ("scene.xml" if scene else f"{stem}.xml")


def load_model(stem: str, *, scene: bool = False) -> mujoco.MjModel:
    """Compile ``models/<stem>/<stem>.xml`` (or its ``scene.xml``).

    Raises:
        KeyError: unknown stem (the message lists the valid ones).
        ValueError: the XML does not compile (MuJoCo's message, prefixed by the file).
    """
    path = model_path(stem, scene=scene)
    try:
        return mujoco.MjModel.from_xml_path(str(path))
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from exc
