"""DL1/DL2 speed: inference on one hour of 125 Hz data, training time per epoch, size.

Inference: the whole ``estimate`` of the shipped dog models (calibration, Madgwick,
windows, batched torch inference, integration) on one simulated hour, and of the paper's
full-width networks (random weights: timing only); the named baseline is MB-DDR's whole
estimate on the same hour. Training: seconds per epoch of each network
on the simulated training set (20 dogs x 120 s, windows every 0.2 s), fast preset.
Parameters and FLOPs per window (FlopCounterMode, 2 x multiply-accumulates). The last line
is machine-readable.

    python benchmarks/bench_dl.py [--hours H] [--threads N]
"""

from __future__ import annotations

import argparse
import os
import time
from dataclasses import replace

import torch

from _timing import best_time_s
from dogdr.methods.dl import DlEstimator, DlModel, train_model
from dogdr.methods.mb import MbEstimator
from dogdr.nn.models import (
    DirectionNet,
    HeadingTransformer,
    ResNetConfig,
    SpeedNet,
    count_parameters,
    flops_per_window,
)
from dogdr.nn.train import TrainConfig
from dogdr.sim import default_config, simulate, simulate_dataset


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--hours", type=float, default=1.0, help="simulated duration [h]")
    parser.add_argument("--threads", type=int, default=torch.get_num_threads(),
                        help="torch CPU threads")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    os.environ.setdefault("DOGDR_NO_PROGRESS", "1")
    hour = simulate(default_config("dog", duration_s=3600.0 * args.hours), seed=1)
    per_hour = 1.0 / args.hours
    infer = {}
    for method in ("dl1", "dl2"):
        estimator = DlEstimator(method, model=DlModel.load(f"dog-{method}"))
        estimator.estimate(hour)  # warm up (numba, torch)
        infer[method] = best_time_s(lambda e=estimator: e.estimate(hour), 3) * per_hour
    for method in ("dl1", "dl2"):  # the paper's full-width networks (untrained: timing only)
        shipped = DlModel.load(f"dog-{method}")
        paper = TrainConfig.paper(method)  # type: ignore[arg-type]
        resnet = ResNetConfig(width_multiplier=paper.width_multiplier)
        second = DirectionNet(resnet) if method == "dl1" else HeadingTransformer(paper.transformer)
        full = replace(shipped, speed=SpeedNet(resnet).eval(), second=second.eval())
        estimator = DlEstimator(method, model=full)
        estimator.estimate(hour)
        infer[f"{method}_paper_width"] = best_time_s(lambda e=estimator: e.estimate(hour), 3)
        infer[f"{method}_paper_width"] *= per_hour
    mb = MbEstimator()
    mb.estimate(hour)
    mb_s = best_time_s(lambda: mb.estimate(hour), 3) * per_hour
    print(f"inference on 1 h of 125 Hz data (torch threads: {args.threads}):")
    for method, seconds in infer.items():
        print(f"  {method:16s} {seconds:7.3f} s/h   ({seconds / mb_s:6.1f}x MB-DDR's "
              f"{mb_s:.3f} s/h)")
    print(f"  target: DL1 <= 10 s/h: {'met' if infer['dl1'] <= 10.0 else 'NOT met'}")

    train = simulate_dataset("dog", 20, seed=1000, duration_s=120.0)
    config = TrainConfig.fast().with_overrides(epochs=1)
    print("training, fast preset, 1 epoch on 20 simulated dogs x 120 s:")
    for method in ("dl1", "dl2"):
        start = time.perf_counter()
        model = train_model(method, train, config)
        total = time.perf_counter() - start
        windows = model.training["results"]["speed"]["train_windows"]
        print(f"  {method}: {total:.1f} s for both networks and the windowing "
              f"({windows} training windows)")
        for name, network in model.networks().items():
            length = model.window.length
            print(f"    {name:9s} parameters {count_parameters(network):9,d}   "
                  f"FLOPs/window {flops_per_window(network, length):12,d}")
    print(f"dl1_infer_s_per_hour={infer['dl1']:.3f} dl2_infer_s_per_hour={infer['dl2']:.3f}")


if __name__ == "__main__":
    main()
