"""Training one network: Adam, ReduceLROnPlateau, best-validation checkpoint, early stop.

:class:`TrainConfig` holds every setting with two presets: :meth:`TrainConfig.fast` (the
default: small networks, few epochs, minutes on 2 CPU cores) and :meth:`TrainConfig.paper`
(the paper's learning rates, batch sizes, 200 epochs, full-width ResNet-18 and windows:
DL1 lr 0.009, batch 2048, 125-sample windows; DL2 lr 0.0025, batch 1024, 100-sample
windows, the paper's transformer predicting the whole heading increment; the authors'
code's overlaps: none for DL1's dog windows, 90 samples for DL2's), for a GPU.

Multi-GPU / multi-node: run the same command under ``torchrun`` (e.g. ``torchrun
--nproc_per_node 4 --no-python dogdr fit ...``). :func:`init_distributed` joins the process
group that torchrun describes in the environment (NCCL on CUDA, gloo on CPU); the model is
wrapped in DistributedDataParallel, each rank trains on its DistributedSampler shard, the
validation loss is averaged over ranks, and only rank 0 prints progress and writes the
checkpoint. Without torchrun everything runs in one process.
"""

from __future__ import annotations

import copy
import logging
import math
import os
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any, Literal

import numpy as np
import torch
from numpy.typing import NDArray
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn
from torch import Tensor, nn
from torch.utils.data import DataLoader, DistributedSampler, TensorDataset

from dogdr.nn.models import TransformerConfig
from dogdr.nn.windows import WindowConfig

logger = logging.getLogger("dogdr")
FAST_TRANSFORMER = TransformerConfig(
    d_model=32, n_heads=4, n_layers=2, ffn_dim=64, mlp_hidden=32, embed_stride=4
)
"""The fast preset's transformer: the paper's shape, halved, on a 4× shorter sequence."""
LossFn = Callable[[Tensor, Tensor], Tensor]
Method = Literal["dl1", "dl2"]


@dataclass(frozen=True)
class TrainConfig:
    """Training settings, units in the names where there are units.

    Attributes:
        epochs: maximum passes over the training windows.
        batch_size: windows per optimiser step (per process under torchrun).
        learning_rate: Adam's initial step size.
        weight_decay: Adam's L2 penalty.
        lr_factor, lr_patience: ReduceLROnPlateau on the validation loss.
        early_stop_patience: epochs without a better validation loss before stopping.
        width_multiplier: ResNet channel widths × this (1.0 = 64..512).
        seed: seeds numpy and torch (weights, shuffling, dropout).
        device: "auto" (CUDA when present), "cpu" or "cuda".
        val_fraction: share of the training recordings held out for validation (by
            recording, never by window; at least one when there are two or more).
        window: window length, stride and label thresholds.
        transformer: DL2's heading-increment transformer.
        dl2_heading: "residual" (default): the transformer corrects the Madgwick heading
            change across each window; "direct" (the paper): it predicts the whole Δψ.
    """

    epochs: int = 30
    batch_size: int = 256
    learning_rate: float = 3e-3
    weight_decay: float = 0.0
    lr_factor: float = 0.5
    lr_patience: int = 3
    early_stop_patience: int = 8
    width_multiplier: float = 0.25
    seed: int = 0
    device: str = "auto"
    val_fraction: float = 0.2
    window: WindowConfig = field(default_factory=WindowConfig)
    transformer: TransformerConfig = field(default_factory=lambda: FAST_TRANSFORMER)
    dl2_heading: Literal["residual", "direct"] = "residual"

    @classmethod
    def fast(cls) -> TrainConfig:
        """Small and quick on 2 CPU cores (the default)."""
        return cls()

    @classmethod
    def paper(cls, method: Method) -> TrainConfig:
        """The paper's settings for ``method`` (200 epochs, full width: meant for a GPU)."""
        if method == "dl1":
            return cls(epochs=200, batch_size=2048, learning_rate=0.009, width_multiplier=1.0,
                       early_stop_patience=30,
                       window=WindowConfig(window_samples=125, train_stride_samples=125))
        return cls(epochs=200, batch_size=1024, learning_rate=0.0025, width_multiplier=1.0,
                   early_stop_patience=30,
                   window=WindowConfig(window_samples=100, train_stride_samples=10),
                   transformer=TransformerConfig(), dl2_heading="direct")

    @classmethod
    def preset(cls, name: str, method: Method) -> TrainConfig:
        """``fast`` or ``paper`` (for ``method``); a ValueError names the choices."""
        if name == "fast":
            return cls.fast()
        if name == "paper":
            return cls.paper(method)
        raise ValueError(f"unknown preset {name!r}: fast or paper")

    def with_overrides(self, **changes: Any) -> TrainConfig:
        return replace(self, **changes)

    def to_json(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            name: getattr(self, name)
            for name in (
                "epochs", "batch_size", "learning_rate", "weight_decay", "lr_factor",
                "lr_patience", "early_stop_patience", "width_multiplier", "seed", "device",
                "val_fraction", "dl2_heading",
            )
        }
        out["window"] = self.window.to_json()
        out["transformer"] = self.transformer.to_json()
        return out


@dataclass(frozen=True)
class TrainResult:
    """The best model's weights and how training went."""

    state_dict: dict[str, Tensor]
    best_val_loss: float
    epochs_run: int
    history: list[dict[str, float]]


def resolve_device(name: str) -> torch.device:
    """"auto" → CUDA when available, else CPU; a local-rank GPU under torchrun."""
    if name == "auto":
        name = "cuda" if torch.cuda.is_available() else "cpu"
    if name == "cuda" and is_distributed():
        return torch.device("cuda", int(os.environ.get("LOCAL_RANK", "0")))
    return torch.device(name)


def is_distributed() -> bool:
    return torch.distributed.is_available() and torch.distributed.is_initialized()


def rank() -> int:
    return torch.distributed.get_rank() if is_distributed() else 0


def init_distributed() -> bool:
    """Join torchrun's process group when WORLD_SIZE > 1; returns whether it did."""
    if int(os.environ.get("WORLD_SIZE", "1")) <= 1 or is_distributed():
        return is_distributed()
    backend = "nccl" if torch.cuda.is_available() else "gloo"
    torch.distributed.init_process_group(backend=backend)
    if backend == "nccl":
        torch.cuda.set_device(int(os.environ.get("LOCAL_RANK", "0")))
    return True


def seed_everything(seed: int) -> None:
    """Seed torch (weights, shuffling, dropout); dogdr's numpy code takes explicit Generators."""
    torch.manual_seed(seed)


def _loader(
    x: NDArray[np.float32], y: NDArray[np.float32], batch: int, shuffle: bool, seed: int
) -> tuple[DataLoader[tuple[Tensor, ...]], DistributedSampler[Any] | None]:
    dataset = TensorDataset(torch.from_numpy(x), torch.from_numpy(y))
    sampler: DistributedSampler[Any] | None = (
        DistributedSampler(dataset, shuffle=shuffle, seed=seed) if is_distributed() else None
    )
    generator = torch.Generator().manual_seed(seed)
    loader = DataLoader(
        dataset,
        batch_size=batch,
        shuffle=shuffle and sampler is None,
        sampler=sampler,
        generator=generator,
    )
    return loader, sampler


def _mean_loss(
    model: nn.Module, loss_fn: LossFn, loader: DataLoader[tuple[Tensor, ...]], device: torch.device
) -> float:
    model.eval()
    total = torch.zeros(2, dtype=torch.float64, device=device)
    with torch.no_grad():
        for xb, yb in loader:
            xb, yb = xb.to(device), yb.to(device)
            total[0] += loss_fn(model(xb), yb).double() * len(xb)
            total[1] += len(xb)
    if is_distributed():
        torch.distributed.all_reduce(total)
    return float(total[0] / total[1]) if total[1] > 0 else math.nan


def train_network(
    model: nn.Module,
    loss_fn: LossFn,
    train: tuple[NDArray[np.float32], NDArray[np.float32]],
    val: tuple[NDArray[np.float32], NDArray[np.float32]] | None,
    config: TrainConfig,
    name: str,
) -> TrainResult:
    """Train ``model`` on (x, y) arrays; keep the weights of the best validation epoch.

    Without validation windows the training loss selects the best epoch.
    """
    device = resolve_device(config.device)
    model = model.to(device)
    ddp: nn.Module = model
    if is_distributed():
        ddp = nn.parallel.DistributedDataParallel(
            model, device_ids=[device.index] if device.type == "cuda" else None
        )
    train_loader, sampler = _loader(*train, config.batch_size, True, config.seed)
    val_loader = None if val is None or len(val[0]) == 0 else _loader(
        *val, config.batch_size, False, config.seed
    )[0]
    optimiser = torch.optim.Adam(
        ddp.parameters(), lr=config.learning_rate, weight_decay=config.weight_decay
    )
    scheduler = torch.optim.lr_scheduler.ReduceLROnPlateau(
        optimiser, factor=config.lr_factor, patience=config.lr_patience
    )
    best = (math.inf, copy.deepcopy(model.state_dict()))
    history: list[dict[str, float]] = []
    stale = 0
    with _progress(name, config.epochs) as (progress, task):
        for epoch in range(config.epochs):
            if sampler is not None:
                sampler.set_epoch(epoch)
            train_loss = _train_epoch(ddp, loss_fn, train_loader, optimiser, device)
            val_loss = (
                _mean_loss(model, loss_fn, val_loader, device) if val_loader else train_loss
            )
            scheduler.step(val_loss)
            history.append({"epoch": epoch + 1, "train_loss": train_loss, "val_loss": val_loss})
            if val_loss < best[0]:
                best, stale = (val_loss, copy.deepcopy(model.state_dict())), 0
            else:
                stale += 1
            if progress is not None:
                progress.update(
                    task, advance=1,
                    description=f"{name}: epoch {epoch + 1} train {train_loss:.4f} "
                    f"val {val_loss:.4f}",
                )
            if stale >= config.early_stop_patience:
                break
    cpu_state = {key: value.detach().cpu() for key, value in best[1].items()}
    return TrainResult(cpu_state, best[0], len(history), history)


def _train_epoch(
    model: nn.Module,
    loss_fn: LossFn,
    loader: DataLoader[tuple[Tensor, ...]],
    optimiser: torch.optim.Optimizer,
    device: torch.device,
) -> float:
    """One pass; the mean loss over all ranks, so that every rank takes the same decisions."""
    model.train()
    total = torch.zeros(2, dtype=torch.float64, device=device)
    for xb, yb in loader:
        xb, yb = xb.to(device), yb.to(device)
        optimiser.zero_grad(set_to_none=True)
        loss = loss_fn(model(xb), yb)
        loss.backward()  # type: ignore[no-untyped-call]
        optimiser.step()
        total[0] += loss.detach().double() * len(xb)
        total[1] += len(xb)
    if is_distributed():
        torch.distributed.all_reduce(total)
    return float(total[0] / max(float(total[1]), 1.0))


class _progress:
    """A rich progress bar on rank 0 that shows the losses per epoch (no bar elsewhere)."""

    def __init__(self, name: str, epochs: int) -> None:
        self.name, self.epochs = name, epochs
        self.bar: Progress | None = None

    def __enter__(self) -> tuple[Progress | None, Any]:
        if rank() != 0 or os.environ.get("DOGDR_NO_PROGRESS"):
            return None, None
        self.bar = Progress(
            TextColumn("{task.description}"), BarColumn(), TimeElapsedColumn(), transient=False
        )
        self.bar.__enter__()
        return self.bar, self.bar.add_task(self.name, total=self.epochs)

    def __exit__(self, *exc: object) -> None:
        if self.bar is not None:
            self.bar.__exit__(None, None, None)
