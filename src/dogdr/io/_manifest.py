"""Reading dogdr's JSON manifests (recording folders, model folders) with clear errors."""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from dogdr.errors import DataError


def read_manifest_json(
    path: Path, format_name: str, version: int, what: str, required: Sequence[str] = ()
) -> dict[str, Any]:
    """The manifest at ``path``: a JSON object of ``format_name`` at ``version`` holding
    every ``required`` key; a DataError names the file, the line or the field otherwise.

    ``what`` names the folder kind for the missing-file message ("recording", "model").
    """
    try:
        text = Path(path).read_text(encoding="utf-8")
    except FileNotFoundError as exc:
        raise DataError(
            f"no {Path(path).name}: not a dogdr {what} folder", source=str(path)
        ) from exc
    try:
        manifest = json.loads(text)
    except json.JSONDecodeError as exc:
        raise DataError(f"invalid JSON: {exc.msg}", source=str(path), line=exc.lineno) from exc
    if not isinstance(manifest, dict) or manifest.get("format") != format_name:
        raise DataError(f"not a {format_name} manifest", source=str(path), field="format")
    if manifest.get("version") != version:
        raise DataError(
            f"{what} format version {manifest.get('version')!r}, this dogdr reads {version}",
            source=str(path),
            field="version",
        )
    for key in required:
        if key not in manifest:
            raise DataError(f"missing {key!r}", source=str(path), field=key)
    return manifest
