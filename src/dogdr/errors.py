"""The one exception type of dogdr, and the logger that records data repairs.

Every problem with input data raises :class:`DataError`, which names the file (or the
in-memory object), the line and the field when they are known. Repairs that dogdr makes
on its own (a dropped truncated last line, a re-timed duplicate GNSS epoch, a gyro
found to be in deg/s) are logged on the ``dogdr`` logger at WARNING level and recorded
in ``Recording.meta.repairs``.
"""

from __future__ import annotations

import logging

logger = logging.getLogger("dogdr")


class DataError(ValueError):
    """Bad input data: names the source file, and the line and field when known."""

    def __init__(
        self,
        message: str,
        *,
        source: str | None = None,
        line: int | None = None,
        field: str | None = None,
    ) -> None:
        self.message = message
        self.source = source
        self.line = line
        self.field = field
        super().__init__(self._compose())

    def _compose(self) -> str:
        where: list[str] = []
        if self.source is not None:
            where.append(str(self.source))
        if self.line is not None:
            where.append(f"line {self.line}")
        if self.field is not None:
            where.append(f"field '{self.field}'")
        return f"{', '.join(where)}: {self.message}" if where else self.message


def log_repair(source: str, message: str) -> str:
    """Log a repair made to input data and return the text that was logged."""
    text = f"{source}: {message}"
    logger.warning(text)
    return text
