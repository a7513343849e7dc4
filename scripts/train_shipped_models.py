"""Train the small DL1/DL2 models shipped inside the package (src/dogdr/nn/weights/).

    python scripts/train_shipped_models.py [--data ../shared/data/ddr_real_dog] [--epochs 30]

- ``dog-dl1``, ``dog-dl2``: 20 simulated dogs of 120 s (dataset seed 1000), 125 Hz;
- ``robot-dl1``, ``robot-dl2``: 20 simulated robots of 120 s (dataset seed 2000), 100 Hz;
- ``dog-real-dl1``, ``dog-real-dl2``: the real DogMotion folders of the paper's dog training
  split (traj1, traj3, traj4, traj7, traj8, traj11, traj12, traj13) plus the two folders the
  paper does not list (traj2, traj5); never the test folders traj6, traj9, traj10. Only
  when --data points at the dataset.

All with the fast preset (width 0.25, seed 0), so every shipped model can be rebuilt here
on 2 CPU cores in about 10 minutes.
"""

from __future__ import annotations

import argparse
import logging
import os
from pathlib import Path

from dogdr.evaluation import pick
from dogdr.io import load
from dogdr.methods.dl import train_model
from dogdr.nn.train import TrainConfig
from dogdr.protocol import DOGMOTION
from dogdr.sim import simulate_dataset

REAL_TRAIN = DOGMOTION.training_names(with_extras=True)
OUT = Path(__file__).resolve().parents[1] / "src" / "dogdr" / "nn" / "weights"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--data", type=Path, default=None, help="ddr_real_dog folder")
    parser.add_argument("--epochs", type=int, default=30)
    parser.add_argument("--out", type=Path, default=OUT)
    args = parser.parse_args()
    logging.basicConfig(level=logging.ERROR)
    os.environ.setdefault("DOGDR_NO_PROGRESS", "1")
    config = TrainConfig.fast().with_overrides(epochs=args.epochs)
    sets = {
        "dog": (simulate_dataset("dog", 20, seed=1000, duration_s=120.0),
                "simulator: 20 dogs x 120 s, dataset seed 1000"),
        "robot": (simulate_dataset("robot", 20, seed=2000, duration_s=120.0),
                  "simulator: 20 robots x 120 s, dataset seed 2000"),
    }
    if args.data is not None:
        sets["dog-real"] = (pick(load(args.data), REAL_TRAIN),
                            "DogMotion real data: paper training folders + traj2, traj5")
    for name, (recordings, description) in sets.items():
        for method in ("dl1", "dl2"):
            model = train_model(method, recordings, config)
            model.training["dataset"] = description
            folder = model.save(args.out / f"{name}-{method}")
            print(f"{folder}: {model.training['results']}")


if __name__ == "__main__":
    main()
