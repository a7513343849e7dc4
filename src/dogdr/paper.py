"""The paper's own figures that dogdr's reports print beside their measurements.

Only numbers stated in the project's issues (quoting the paper) are here; where the paper's
value for a trajectory or method is not known to dogdr the report shows "—". The paper's
numbers come from the authors' evaluation (initial heading from the ground truth's
start-to-end direction), so they compare with dogdr's ``endpoint`` alignment.
"""

from __future__ import annotations

from typing import Final

# (dataset, method, statistic) -> value in metres; statistic "mean" or "trajectory N"
PAPER_PRMSE_M: Final[dict[tuple[str, str, str], float]] = {
    ("dogmotion", "mb", "trajectory 7"): 16.18,
    ("dogmotion", "dl1", "mean"): 2.91,
    ("dogmotion", "dl2", "mean"): 19.40,
    ("grandtour", "mb", "mean"): 25.93,
    ("grandtour", "dl1", "mean"): 12.92,
    ("grandtour", "dl2", "mean"): 5.25,
}
PAPER_ADE_M: Final[dict[tuple[str, str, str], float]] = {
    ("dogmotion", "mb", "trajectory 7"): 10.46,
    ("dogmotion", "dl1", "mean"): 4.12,
    ("dogmotion", "dl2", "mean"): 4.12,
}
PAPER_ALIGNMENT: Final = "endpoint"


def paper_value(table: dict[tuple[str, str, str], float], dataset: str, method: str,
                statistic: str) -> float | None:
    """The paper's figure, or None when dogdr does not know it."""
    return table.get((dataset, method, statistic))
