"""Accuracy of DL1 and DL2 against MB-DDR (the named baseline), simulator and real data.

Simulator: 20 dogs x 120 s train (dataset seed 100), 5 held out (seed 200); MB-DDR's k
from the first training dog. Real data (with --data): train on the paper's dog training
folders plus traj2 and traj5, MB-DDR's k from traj3, test on traj6, traj9, traj10. Prints
PRMSE and ADE per test recording and their means under the `start` and `endpoint`
alignments, and the ratios to MB-DDR; the last line is machine-readable.

    python benchmarks/accuracy_dl.py [--data ../shared/data/ddr_real_dog] [--epochs 30]
        [--seed 0] [--preset fast|paper]
"""

from __future__ import annotations

import argparse
import logging
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from dogdr.data import Recording
from dogdr.evaluation import MethodResult, evaluate, pick
from dogdr.io import load
from dogdr.methods import Estimator
from dogdr.methods.dl import DlEstimator
from dogdr.methods.mb import MbEstimator
from dogdr.nn.train import TrainConfig
from dogdr.protocol import DOGMOTION
from dogdr.sim import simulate_dataset

REAL_TRAIN = DOGMOTION.training_names(with_extras=True)
REAL_TEST = DOGMOTION.names(DOGMOTION.test)


def run(
    label: str, calibration: Sequence[Recording], train: Sequence[Recording],
    test: Sequence[Recording], config_for: dict[str, TrainConfig],
) -> dict[str, float]:
    estimators: list[Estimator] = [MbEstimator().fit(list(calibration))]
    for method in ("dl1", "dl2"):
        estimators.append(DlEstimator(method, config_for[method]).fit(list(train)))  # type: ignore[arg-type]
    results = evaluate(estimators, test, ["start", "endpoint"])
    minutes = sum(r.duration_s for r in train) / 60.0
    print(f"== {label}: {len(train)} training recordings ({minutes:.1f} min of IMU), "
          f"{len(test)} test")
    return summarise(results)


def summarise(results: Sequence[MethodResult]) -> dict[str, float]:
    out: dict[str, float] = {}
    for mode in ("start", "endpoint"):
        for method in ("mb", "dl1", "dl2"):
            chosen = [r for r in results if r.method == method]
            prmse = [r.metrics[mode].prmse_m for r in chosen]  # type: ignore[index]
            ade = [r.metrics[mode].ade_m for r in chosen]  # type: ignore[index]
            out[f"{method}_{mode}_prmse"] = float(np.mean(prmse))
            out[f"{method}_{mode}_ade"] = float(np.mean(ade))
            cells = " ".join(f"{r.recording}:{p:.2f}/{a:.2f}" for r, p, a in
                             zip(chosen, prmse, ade, strict=True))
            print(f"  {mode:8s} {method:4s} PRMSE/ADE [m] {cells}  mean {np.mean(prmse):.2f} / "
                  f"{np.mean(ade):.2f}")
        for method in ("dl1", "dl2"):
            print(f"  {mode:8s} {method} / mb: PRMSE "
                  f"{out[f'{method}_{mode}_prmse'] / out[f'mb_{mode}_prmse']:.2f}x, ADE "
                  f"{out[f'{method}_{mode}_ade'] / out[f'mb_{mode}_ade']:.2f}x")
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--data", type=Path, default=None, help="ddr_real_dog folder")
    parser.add_argument("--epochs", type=int, default=None, help="override the preset")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--preset", choices=["fast", "paper"], default="fast")
    args = parser.parse_args()
    logging.basicConfig(level=logging.ERROR)
    os.environ.setdefault("DOGDR_NO_PROGRESS", "1")
    config_for = {}
    for method in ("dl1", "dl2"):
        config = TrainConfig.preset(args.preset, method).with_overrides(seed=args.seed)  # type: ignore[arg-type]
        config_for[method] = config if args.epochs is None else config.with_overrides(
            epochs=args.epochs)
    train = simulate_dataset("dog", 20, seed=100, duration_s=120.0)
    test = simulate_dataset("dog", 5, seed=200, duration_s=120.0)
    sim = run("simulator", train[:1], train, test, config_for)
    line = (f"sim_dl1_prmse={sim['dl1_start_prmse']:.3f} sim_dl2_prmse={sim['dl2_start_prmse']:.3f}"
            f" sim_mb_prmse={sim['mb_start_prmse']:.3f}")
    if args.data is not None:
        recordings = load(args.data)
        real = run("real DogMotion", pick(recordings, ["traj3"]), pick(recordings, REAL_TRAIN),
                   pick(recordings, REAL_TEST), config_for)
        line += (f" real_dl1_prmse={real['dl1_start_prmse']:.3f}"
                 f" real_dl1_ade={real['dl1_start_ade']:.3f}"
                 f" real_mb_prmse={real['mb_start_prmse']:.3f}"
                 f" real_mb_ade={real['mb_start_ade']:.3f}")
    print(line)


if __name__ == "__main__":
    main()
