"""Loading the MJCF twins in ``models/<stem>/`` by stem, with errors that name the file.

The folder is the repository's ``models/`` (:data:`MODELS_DIR`) unless the environment
variable ``OSMC_MODELS_DIR`` (:data:`MODELS_DIR_ENV`) names another one; it is read at
every call, so a test or a user can point it elsewhere (an empty folder proves that a
replay reads no model from disk: every load then fails, naming the folder).
"""

from __future__ import annotations

import os
from pathlib import Path

import mujoco

__all__ = ["MODELS_DIR", "MODELS_DIR_ENV", "load_model", "model_path", "model_stems", "models_dir"]

MODELS_DIR = Path(__file__).resolve().parent.parent / "models"
MODELS_DIR_ENV = "OSMC_MODELS_DIR"


def models_dir() -> Path:
    """The folder models are loaded from: ``$OSMC_MODELS_DIR`` when set (and not empty),
    else :data:`MODELS_DIR`. Raises KeyError when the folder named does not exist."""
    override = os.environ.get(MODELS_DIR_ENV, "").strip()
    if not override:
        return MODELS_DIR
    folder = Path(override).expanduser()
    if not folder.is_dir():
        raise KeyError(f"{MODELS_DIR_ENV}={override!r} is not a folder")
    return folder


def model_stems() -> tuple[str, ...]:
    """Every model folder holding ``<stem>/<stem>.xml``."""
    root = models_dir()
    return tuple(sorted(p.name for p in root.iterdir() if (p / f"{p.name}.xml").is_file()))


def model_path(stem: str, *, scene: bool = False) -> Path:
    root = models_dir()
    stems = model_stems()
    if stem not in stems:
        where = f" in {root} (from {MODELS_DIR_ENV})" if root != MODELS_DIR else ""
        raise KeyError(f"unknown model {stem!r}{where}; valid models: {', '.join(stems) or 'none'}")
    return root / stem / ("scene.xml" if scene else f"{stem}.xml")


def load_model(stem: str, *, scene: bool = False) -> mujoco.MjModel:
    """Compile ``<models>/<stem>/<stem>.xml`` (or its ``scene.xml``).

    Raises:
        KeyError: unknown stem (the message lists the valid ones).
        ValueError: the XML does not compile (MuJoCo's message, prefixed by the file).
    """
    path = model_path(stem, scene=scene)
    try:
        return mujoco.MjModel.from_xml_path(str(path))
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from exc
