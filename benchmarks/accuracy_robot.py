"""The paper's robot protocol on the simulator's robot: all four methods, named baseline MB-DDR.

17 simulated ANYmal-like recordings (100 Hz IMU, 10 Hz RTK ground truth, dataset seed
3000) stand in for the paper's 17 GrandTour trajectories: train {1-6, 8-15}, test
{7, 16, 17}, MB-DDR's Weinberg gain from 12 (dogdr.protocol.GRANDTOUR). Prints PRMSE and
ADE per test trajectory and their means under `start` and `endpoint`; the last line is
machine-readable.

    python benchmarks/accuracy_robot.py [--duration-s 180] [--epochs 30] [--seed 0]
"""

from __future__ import annotations

import argparse
import logging
import os
from dataclasses import replace

import numpy as np

from dogdr.data import Recording
from dogdr.evaluation import evaluate
from dogdr.methods import Estimator, create
from dogdr.methods.dl import DlEstimator
from dogdr.nn.train import TrainConfig
from dogdr.protocol import GRANDTOUR
from dogdr.sim import simulate_dataset

METHODS = ("ins", "mb", "dl1", "dl2")


def robot_set(duration_s: float) -> list[Recording]:
    """17 simulated robots named gt_01..gt_17 (the paper's trajectory numbers)."""
    recordings = simulate_dataset("robot", 17, seed=3000, duration_s=duration_s)
    return [replace(r, name=f"gt_{i:02d}") for i, r in enumerate(recordings, start=1)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--duration-s", type=float, default=180.0)
    parser.add_argument("--epochs", type=int, default=30)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    logging.basicConfig(level=logging.ERROR)
    os.environ.setdefault("DOGDR_NO_PROGRESS", "1")
    recordings = robot_set(args.duration_s)
    spec = GRANDTOUR.with_mapping({i: f"gt_{i:02d}" for i in range(1, 18)})
    train = spec.select(recordings, spec.train, "train")
    test = spec.select(recordings, spec.test, "test")
    calibration = spec.select(recordings, [spec.calibration], "calibration")
    config = TrainConfig.fast().with_overrides(epochs=args.epochs, seed=args.seed)
    estimators: list[Estimator] = [create("ins"), create("mb").fit(calibration)]
    estimators += [DlEstimator(m, config).fit(train) for m in ("dl1", "dl2")]  # type: ignore[arg-type]
    results = evaluate(estimators, test, ["start", "endpoint"])
    minutes = sum(r.duration_s for r in train) / 60.0
    print(f"robot protocol on the simulator: {len(train)} train ({minutes:.0f} min), test "
          f"{[r.name for r in test]}, k from {calibration[0].name}")
    means = {}
    for mode in ("start", "endpoint"):
        for method in METHODS:
            rows = [r for r in results if r.method == method]
            prmse = [r.metrics[mode].prmse_m for r in rows]  # type: ignore[index]
            ade = [r.metrics[mode].ade_m for r in rows]  # type: ignore[index]
            means[(method, mode)] = float(np.mean(prmse))
            cells = " ".join(f"{r.recording}:{p:.2f}/{a:.2f}" for r, p, a in
                             zip(rows, prmse, ade, strict=True))
            print(f"  {mode:8s} {method:4s} PRMSE/ADE [m] {cells}  mean {np.mean(prmse):.2f} / "
                  f"{np.mean(ade):.2f}")
    print(" ".join(f"{m}_prmse={means[(m, 'start')]:.3f}" for m in METHODS))


if __name__ == "__main__":
    main()
