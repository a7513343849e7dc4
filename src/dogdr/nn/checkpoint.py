"""Model folders: networks' state_dicts plus one JSON file of everything needed to use them.

```
MODEL_DIR/
  model.json     {"format": "dogdr-model", "version": 1, "method": "dl1" | "dl2",
                  "rate_hz", "window": {...}, "normalisation": {"mean", "std"},
                  "networks": {NAME: {"file", "kind", "config"}}, "training": {...},
                  "versions": {"dogdr", "torch", "numpy"}, "created_utc"}
  speed.pt       state_dict of the speed ResNet
  direction.pt   (DL1) state_dict of the direction ResNet
  heading.pt     (DL2) state_dict of the heading-increment transformer
```
Weights are read with ``torch.load(..., weights_only=True)`` (no pickled code runs). A
missing, corrupted or mismatched file gives a DataError that names it. Files are written
atomically.
"""

from __future__ import annotations

import datetime as dt
import io
import json
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

import dogdr
from dogdr.errors import DataError
from dogdr.io._atomic import atomic_write_bytes, atomic_write_text
from dogdr.io._manifest import read_manifest_json

FORMAT_NAME = "dogdr-model"
FORMAT_VERSION = 1
MANIFEST = "model.json"
SHIPPED_PACKAGE = "dogdr.nn"
SHIPPED_FOLDER = "weights"


def versions() -> dict[str, str]:
    return {"dogdr": dogdr.__version__, "torch": torch.__version__, "numpy": np.__version__}


def write_model_dir(
    folder: Path, manifest: dict[str, Any], networks: dict[str, nn.Module]
) -> Path:
    """Write each network's state_dict and then the manifest (which marks completeness)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    for name, network in networks.items():
        buffer = io.BytesIO()
        torch.save(network.state_dict(), buffer)
        atomic_write_bytes(folder / manifest["networks"][name]["file"], buffer.getvalue())
    full = {
        "format": FORMAT_NAME,
        "version": FORMAT_VERSION,
        **manifest,
        "versions": versions(),
        "created_utc": dt.datetime.now(dt.UTC).isoformat(timespec="seconds"),
    }
    atomic_write_text(folder / MANIFEST, json.dumps(full, indent=2) + "\n")
    return folder


def read_manifest(folder: Path) -> dict[str, Any]:
    required = ("method", "rate_hz", "window", "normalisation", "networks")
    return read_manifest_json(Path(folder) / MANIFEST, FORMAT_NAME, FORMAT_VERSION, "model",
                              required)


def load_state(path: Path, network: nn.Module) -> nn.Module:
    """Load ``path`` (weights only) into ``network``; DataError when corrupt or mismatched."""
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except FileNotFoundError as exc:
        raise DataError("missing weights file", source=str(path)) from exc
    except Exception as exc:  # torch raises several types for a damaged file
        raise DataError(f"cannot read the weights (corrupted?): {exc}", source=str(path)) from exc
    if not isinstance(state, dict):
        raise DataError("not a state_dict", source=str(path))
    try:
        network.load_state_dict(state, strict=True)
    except RuntimeError as exc:
        first = str(exc).splitlines()[0]
        raise DataError(
            f"the weights do not match the network described in {MANIFEST}: {first}",
            source=str(path),
        ) from exc
    return network.eval()


def shipped_model_dir(name: str) -> Path:
    """The folder of a model shipped inside the package (``dog``, ``robot``, ``dog-real``)."""
    root = Path(str(resources.files(SHIPPED_PACKAGE).joinpath(SHIPPED_FOLDER)))
    folder = root / name
    if not (folder / MANIFEST).is_file():
        available = sorted(p.name for p in root.iterdir() if (p / MANIFEST).is_file()) if (
            root.is_dir()
        ) else []
        raise DataError(
            f"no shipped model {name!r} (shipped: {available}); pass a model folder",
            field="model",
        )
    return folder


def resolve_model_dir(spec: str | Path) -> Path:
    """A model folder path, or the name of a shipped model."""
    path = Path(spec)
    if (path / MANIFEST).is_file():
        return path
    if path.exists():
        raise DataError(f"no {MANIFEST} in this folder", source=str(path))
    return shipped_model_dir(str(spec))
