"""Where the model files (``models/``) are: installed as package data, or in a source checkout."""

from __future__ import annotations

from importlib import resources
from pathlib import Path


def models_dir() -> Path:
    """Folder holding scene.xml, inchworm.xml, params.toml and surfaces.toml."""
    try:
        return Path(str(resources.files("inchworm_mj.models")))
    except ModuleNotFoundError:  # running from a source tree whose inchworm_mj/ shadows the install
        return Path(__file__).resolve().parent.parent / "models"
