"""The paper's evaluation protocols: which trajectories train, test and calibrate what.

The paper numbers its trajectories 1..N; datasets name recordings differently. A
:class:`Protocol` holds the paper's split and a mapping from paper numbers to recording
names:

- ``dogmotion``: train {1-3, 5, 6, 9-12}, test {4, 7, 8}, Weinberg gain from 2; the mapping
  to DogMotion folders ships with dogdr (matched by path length and duration in the
  dataset's README; paper trajectory 11 has no folder);
- ``grandtour``: train {1-6, 8-15}, test {7, 16, 17}, Weinberg gain from 12; the paper does
  not publish which GrandTour missions these are, so the user supplies the mapping in a
  small CSV file (``paper,recording`` per line; :func:`write_mapping_template` writes one to
  fill in).

Trajectories whose recording is missing from a dataset are reported and skipped.
"""

from __future__ import annotations

import logging
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

from dogdr.data import Recording, Subject
from dogdr.errors import DataError
from dogdr.io._atomic import atomic_write_text

logger = logging.getLogger("dogdr")


@dataclass(frozen=True)
class Protocol:
    """A paper's split of its trajectories and their recording names.

    Attributes:
        name: the protocol's name.
        subject: "dog" or "robot".
        train, test: paper trajectory numbers.
        calibration: the paper trajectory that calibrates MB-DDR's Weinberg gain.
        mapping: paper number → recording name (a folder, mission or bag name).
        extra: recordings outside the paper's table that may join the training set.
    """

    name: str
    subject: Subject
    train: tuple[int, ...]
    test: tuple[int, ...]
    calibration: int
    mapping: dict[int, str] = field(default_factory=dict)
    extra: tuple[str, ...] = ()

    def training_names(self, *, with_extras: bool = False) -> list[str]:
        """The training trajectories' recording names (plus the extras), in natural order."""
        from dogdr.io.ddr import natural_key

        names = self.names(self.train) + (list(self.extra) if with_extras else [])
        return sorted(names, key=natural_key)

    def with_mapping(self, mapping: dict[int, str]) -> Protocol:
        return replace(self, mapping=dict(mapping))

    def names(self, numbers: Iterable[int]) -> list[str]:
        """Recording names of the paper trajectories that have one (others are skipped)."""
        return [self.mapping[n] for n in numbers if n in self.mapping]

    def select(
        self, recordings: Sequence[Recording], numbers: Iterable[int], role: str
    ) -> list[Recording]:
        """The recordings of ``numbers`` present in ``recordings``; the missing are logged."""
        by_name = {r.name: r for r in recordings}
        chosen, missing = [], []
        for number in numbers:
            name = self.mapping.get(number)
            if name is None or name not in by_name:
                missing.append(f"{number} ({name or 'no recording mapped'})")
            else:
                chosen.append(by_name[name])
        if missing:
            logger.warning(
                "%s protocol, %s: trajectories missing and skipped: %s",
                self.name, role, ", ".join(missing),
            )
        return chosen


DOGMOTION = Protocol(
    name="dogmotion",
    subject="dog",
    train=(1, 2, 3, 5, 6, 9, 10, 11, 12),
    test=(4, 7, 8),
    calibration=2,
    mapping={1: "traj1", 2: "traj3", 3: "traj4", 4: "traj6", 5: "traj7", 6: "traj8",
             7: "traj9", 8: "traj10", 9: "traj11", 10: "traj12", 12: "traj13"},
    extra=("traj2", "traj5"),
)
GRANDTOUR = Protocol(
    name="grandtour",
    subject="robot",
    train=(1, 2, 3, 4, 5, 6, 8, 9, 10, 11, 12, 13, 14, 15),
    test=(7, 16, 17),
    calibration=12,
)
PROTOCOLS = {p.name: p for p in (DOGMOTION, GRANDTOUR)}
N_GRANDTOUR_TRAJECTORIES = 17


def protocol(name: str, mapping_file: Path | None = None) -> Protocol:
    """A protocol by name, its mapping replaced by ``mapping_file`` when given."""
    if name not in PROTOCOLS:
        raise DataError(f"unknown protocol {name!r}: one of {sorted(PROTOCOLS)}", field="protocol")
    chosen = PROTOCOLS[name]
    if mapping_file is not None:
        chosen = chosen.with_mapping(read_mapping(mapping_file))
    if not chosen.mapping:
        raise DataError(
            f"the {name} protocol needs a mapping from the paper's trajectory numbers to "
            "recording names (--mapping FILE; `dogdr mapping-template` writes one to fill in)",
            field="mapping",
        )
    return chosen


def read_mapping(path: Path) -> dict[int, str]:
    """A ``paper,recording`` CSV: a header line, then one trajectory per line.

    ``#`` starts a comment; a line with an empty name leaves that trajectory unmapped.
    """
    text = _read(path)
    mapping: dict[int, str] = {}
    lines = [(n, line.split("#")[0].strip()) for n, line in enumerate(text.splitlines(), 1)]
    content = [(n, line) for n, line in lines if line]
    if not content or [c.strip() for c in content[0][1].split(",")] != ["paper", "recording"]:
        raise DataError("expected the header 'paper,recording'", source=str(path), line=1)
    for number, line in content[1:]:
        cells = [cell.strip() for cell in line.split(",")]
        if len(cells) != 2:
            raise DataError(f"expected 'number,name', got {line!r}", source=str(path),
                            line=number)
        try:
            paper = int(cells[0])
        except ValueError:
            raise DataError(f"paper trajectory {cells[0]!r} is not an integer",
                            source=str(path), line=number, field="paper") from None
        if paper in mapping:
            raise DataError(f"trajectory {paper} mapped twice", source=str(path), line=number)
        if cells[1]:
            mapping[paper] = cells[1]
    return mapping


def _read(path: Path) -> str:
    try:
        return Path(path).read_text(encoding="utf-8")
    except FileNotFoundError as exc:
        raise DataError("mapping file not found", source=str(path)) from exc


def write_mapping_template(path: Path, chosen: Protocol = GRANDTOUR) -> Path:
    """A mapping file listing every paper trajectory with an empty name to fill in."""
    roles = {n: "train" for n in chosen.train} | {n: "test" for n in chosen.test}
    roles[chosen.calibration] += ", Weinberg gain"
    lines = [
        f"# {chosen.name}: the paper's trajectory numbers -> your recording names",
        "# (mission folder or bag names). Fill in the names; an empty name is skipped.",
        "paper,recording",
    ]
    lines += [f"{n},  # {roles[n]}" for n in sorted(roles)]
    atomic_write_text(path, "\n".join(lines) + "\n")
    return Path(path)


__all__ = [
    "DOGMOTION",
    "GRANDTOUR",
    "PROTOCOLS",
    "Protocol",
    "protocol",
    "read_mapping",
    "write_mapping_template",
]
