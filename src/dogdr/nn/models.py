"""Neural network architectures of DL1-DDR and DL2-DDR (PyTorch).

DESIGN.md §1 specifies two networks, both fed windows of body-frame IMU samples shaped
``(batch, channels, time)`` with the six channels ``[f_x, f_y, f_z, ω_x, ω_y, ω_z]``
(specific force in m/s², angular rate in rad/s, z-scored upstream by the window code):

- **DL1-DDR.** A 1-D ResNet-18 (:class:`ResNet1d`: kernel-7 stride-2 stem, max-pool, four
  stages of :class:`BasicBlock1d` with strides 1, 2, 2, 2 and widths 64/128/256/512,
  global average pooling). :class:`SpeedNet` puts ``Linear → softplus`` on it and regresses
  the speed in m/s (:func:`speed_loss`, MSE). :class:`DirectionNet` puts ``Linear(·, 2)`` on
  it and L2-normalises the output to a unit vector ``[cos, sin]`` (:func:`direction_loss`,
  ``1 − cos``). A 1 s body-frame window cannot observe absolute heading (DESIGN.md §1), so
  the vector is the heading *change* over the window, or the direction of motion relative
  to the body, whichever the labels say.
- **DL2-DDR.** :class:`HeadingTransformer`: a ``Conv1d(k=3)`` embedding scaled by
  ``sqrt(d_model)`` plus a sinusoidal positional encoding, post-norm transformer encoder
  layers, the last time step through an MLP → heading increment Δψ in rad
  (:func:`heading_loss`, MSE in rad²).

Conventions and decisions a user must know:

- Speed uses ``softplus`` rather than the authors' ReLU: the output is ≥ 0 as a speed must
  be, and the gradient never dies at zero.
- Convolutions have no bias (batch norm follows each); weights are initialised as
  torchvision's ResNet (Kaiming normal, fan-out, ReLU gain; BN γ = 1, β = 0), so two models
  built after the same ``torch.manual_seed`` are identical.
- The transformer's encoder layers are built one by one (not ``nn.TransformerEncoder``,
  which deep-copies one layer and so starts every layer with the same weights).
- :func:`flops_per_window` counts 2 × multiply-accumulates of convolutions, linear layers
  and attention matmuls for one window (batch 1), with ``FlopCounterMode``; batch norm,
  activations, softmax, pooling and additions are not counted.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, fields
from typing import Any

import torch
import torch.nn.functional as F
from torch import Tensor, nn
from torch.utils.flop_counter import FlopCounterMode

from dogdr.errors import DataError

__all__ = [
    "BasicBlock1d",
    "DirectionNet",
    "HeadingTransformer",
    "ResNet1d",
    "ResNetConfig",
    "SpeedNet",
    "TransformerConfig",
    "count_parameters",
    "direction_loss",
    "flops_per_window",
    "heading_loss",
    "sinusoidal_positional_encoding",
    "speed_loss",
]

MIN_WIDTH = 4
"""Smallest channel count a width multiplier may produce."""

STAGE_STRIDES = (1, 2, 2, 2)
"""Temporal stride of the first block of each ResNet stage."""


# --------------------------------------------------------------------------- configs


def _require(condition: bool, message: str, field: str) -> None:
    """Raise :class:`DataError` naming ``field`` unless ``condition`` holds."""
    if not condition:
        raise DataError(message, source="model config", field=field)


def _config_from_json(
    cls_name: str, known: set[str], d: Mapping[str, Any], tuple_fields: set[str]
) -> dict[str, Any]:
    """Check the keys of a JSON config dict and turn its lists back into tuples."""
    unknown = sorted(set(d) - known)
    if unknown:
        raise DataError(f"unknown {cls_name} keys {unknown}", source="model config")
    return {k: tuple(v) if k in tuple_fields else v for k, v in d.items()}


@dataclass(frozen=True)
class ResNetConfig:
    """Shape of a :class:`ResNet1d`.

    ``widths`` are the channel counts of the four stages before scaling; ``blocks`` the
    number of :class:`BasicBlock1d` per stage; every width is multiplied by
    ``width_multiplier``, rounded, and kept at least :data:`MIN_WIDTH` channels.
    """

    in_channels: int = 6
    widths: tuple[int, int, int, int] = (64, 128, 256, 512)
    blocks: tuple[int, int, int, int] = (2, 2, 2, 2)
    width_multiplier: float = 1.0
    stem_kernel: int = 7

    def __post_init__(self) -> None:
        _require(self.in_channels >= 1, "must be >= 1", "in_channels")
        _require(len(self.widths) == 4 and min(self.widths) >= 1, "4 widths >= 1", "widths")
        _require(len(self.blocks) == 4 and min(self.blocks) >= 1, "4 counts >= 1", "blocks")
        _require(self.width_multiplier > 0.0, "must be > 0", "width_multiplier")
        _require(self.stem_kernel >= 1 and self.stem_kernel % 2 == 1, "odd >= 1", "stem_kernel")

    def scaled_widths(self) -> tuple[int, int, int, int]:
        """Stage widths ``max(MIN_WIDTH, round(w · width_multiplier))``."""
        w0, w1, w2, w3 = (max(MIN_WIDTH, round(w * self.width_multiplier)) for w in self.widths)
        return (w0, w1, w2, w3)

    def to_json(self) -> dict[str, Any]:
        """A JSON-serialisable dict (tuples as lists)."""
        return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> ResNetConfig:
        """Inverse of :meth:`to_json`; missing keys take their defaults."""
        known = {f.name for f in fields(cls)}
        return cls(**_config_from_json(cls.__name__, known, d, {"widths", "blocks"}))


@dataclass(frozen=True)
class TransformerConfig:
    """Shape of a :class:`HeadingTransformer` (defaults: DESIGN.md §1 DL2-DDR).

    ``max_len`` is the longest window (samples) the positional encoding covers.
    """

    in_channels: int = 6
    d_model: int = 64
    n_heads: int = 4
    n_layers: int = 3
    ffn_dim: int = 128
    dropout: float = 0.1
    mlp_hidden: int = 64
    max_len: int = 1024
    embed_stride: int = 1

    def __post_init__(self) -> None:
        names = ("in_channels", "d_model", "n_heads", "n_layers", "ffn_dim", "mlp_hidden",
                 "embed_stride")
        for name in names:
            _require(getattr(self, name) >= 1, "must be >= 1", name)
        _require(self.d_model % self.n_heads == 0, "d_model must divide by n_heads", "n_heads")
        _require(0.0 <= self.dropout < 1.0, "must be in [0, 1)", "dropout")
        _require(self.max_len >= 1, "must be >= 1", "max_len")

    def to_json(self) -> dict[str, Any]:
        """A JSON-serialisable dict."""
        return asdict(self)

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> TransformerConfig:
        """Inverse of :meth:`to_json`; missing keys take their defaults."""
        known = {f.name for f in fields(cls)}
        return cls(**_config_from_json(cls.__name__, known, d, set()))


# --------------------------------------------------------------------------- ResNet


def _check_windows(x: Tensor, in_channels: int) -> None:
    """Raise ``ValueError`` unless ``x`` is ``(batch, in_channels, time)``."""
    if x.ndim != 3 or x.shape[1] != in_channels:
        raise ValueError(
            f"expected windows shaped (batch, {in_channels}, time), got {tuple(x.shape)}"
        )


def _conv3(in_ch: int, out_ch: int, stride: int) -> nn.Conv1d:
    """Kernel-3 convolution, 'same' padding, no bias."""
    return nn.Conv1d(in_ch, out_ch, kernel_size=3, stride=stride, padding=1, bias=False)


class BasicBlock1d(nn.Module):
    """ResNet BasicBlock in 1-D: ``y = ReLU(BN(conv3(ReLU(BN(conv3(x))))) + shortcut(x))``.

    The shortcut is the identity, or ``BN(conv1x1(x))`` with the block's stride when the
    stride is not 1 or the channel count changes.
    """

    def __init__(self, in_ch: int, out_ch: int, stride: int = 1) -> None:
        super().__init__()
        self.conv1 = _conv3(in_ch, out_ch, stride)
        self.bn1 = nn.BatchNorm1d(out_ch)
        self.conv2 = _conv3(out_ch, out_ch, 1)
        self.bn2 = nn.BatchNorm1d(out_ch)
        self.downsample: nn.Module = nn.Identity()
        if stride != 1 or in_ch != out_ch:
            self.downsample = nn.Sequential(
                nn.Conv1d(in_ch, out_ch, kernel_size=1, stride=stride, bias=False),
                nn.BatchNorm1d(out_ch),
            )

    def forward(self, x: Tensor) -> Tensor:
        """``(batch, in_ch, T) → (batch, out_ch, ceil(T / stride))``."""
        out: Tensor = F.relu(self.bn1(self.conv1(x)), inplace=True)
        out = self.bn2(self.conv2(out))
        identity: Tensor = self.downsample(x)
        return F.relu(out + identity, inplace=True)


def _make_stage(in_ch: int, out_ch: int, n_blocks: int, stride: int) -> nn.Sequential:
    """``n_blocks`` BasicBlocks; only the first changes stride and width."""
    blocks = [BasicBlock1d(in_ch, out_ch, stride)]
    blocks += [BasicBlock1d(out_ch, out_ch, 1) for _ in range(n_blocks - 1)]
    return nn.Sequential(*blocks)


def _init_resnet_weights(module: nn.Module) -> None:
    """torchvision's ResNet init: Kaiming normal (fan-out, ReLU) convs, BN γ = 1, β = 0."""
    for m in module.modules():
        if isinstance(m, nn.Conv1d):
            nn.init.kaiming_normal_(m.weight, mode="fan_out", nonlinearity="relu")
        elif isinstance(m, nn.BatchNorm1d):
            nn.init.ones_(m.weight)
            nn.init.zeros_(m.bias)


class ResNet1d(nn.Module):
    """1-D ResNet feature extractor (ResNet-18 with the default config).

    Kernel-7 stride-2 stem conv + BN + ReLU + max-pool(3, stride 2), four stages of
    BasicBlocks (strides 1, 2, 2, 2), global average pooling over time → a feature vector
    of ``feature_dim`` (the last stage's width). Time shrinks 32× before pooling; any
    window length ≥ 1 works.
    """

    feature_dim: int

    def __init__(self, config: ResNetConfig) -> None:
        super().__init__()
        self.config = config
        widths = config.scaled_widths()
        self.stem = nn.Sequential(
            nn.Conv1d(
                config.in_channels,
                widths[0],
                kernel_size=config.stem_kernel,
                stride=2,
                padding=config.stem_kernel // 2,
                bias=False,
            ),
            nn.BatchNorm1d(widths[0]),
            nn.ReLU(inplace=True),
            nn.MaxPool1d(kernel_size=3, stride=2, padding=1),
        )
        in_widths = (widths[0], *widths[:3])
        self.stages = nn.Sequential(
            *(
                _make_stage(cin, cout, n, s)
                for cin, cout, n, s in zip(
                    in_widths, widths, config.blocks, STAGE_STRIDES, strict=True
                )
            )
        )
        self.pool = nn.AdaptiveAvgPool1d(1)
        self.feature_dim = widths[3]
        _init_resnet_weights(self)

    def forward(self, x: Tensor) -> Tensor:
        """``x`` (batch, channels, time) → features (batch, feature_dim)."""
        _check_windows(x, self.config.in_channels)
        h = self.stages(self.stem(x))
        return torch.flatten(self.pool(h), 1)


class SpeedNet(nn.Module):
    """DL1/DL2 speed regressor: ``v = softplus(Linear(ResNet1d(x)))`` in m/s, ≥ 0."""

    def __init__(self, config: ResNetConfig | None = None) -> None:
        super().__init__()
        self.config = config if config is not None else ResNetConfig()
        self.backbone = ResNet1d(self.config)
        self.head = nn.Linear(self.backbone.feature_dim, 1)

    def forward(self, x: Tensor) -> Tensor:
        """``x`` (batch, channels, time) → speed (batch,) in m/s."""
        return F.softplus(self.head(self.backbone(x))).squeeze(-1)


class DirectionNet(nn.Module):
    """DL1 direction regressor: ``u = n / ‖n‖`` = [cos, sin], ``n = Linear(ResNet1d(x))`` ∈ R²."""

    def __init__(self, config: ResNetConfig | None = None) -> None:
        super().__init__()
        self.config = config if config is not None else ResNetConfig()
        self.backbone = ResNet1d(self.config)
        self.head = nn.Linear(self.backbone.feature_dim, 2)

    def forward(self, x: Tensor) -> Tensor:
        """``x`` (batch, channels, time) → unit vectors (batch, 2) ``[cos, sin]``."""
        return F.normalize(self.head(self.backbone(x)), p=2.0, dim=-1)


# --------------------------------------------------------------------------- transformer


def sinusoidal_positional_encoding(max_len: int, d_model: int) -> Tensor:
    """``PE[t, 2i] = sin(t / 10000^(2i/d))``, ``PE[t, 2i+1] = cos(t / 10000^(2i/d))``.

    Vaswani et al. (2017); returns ``(max_len, d_model)`` float32.
    """
    t = torch.arange(max_len, dtype=torch.float64).unsqueeze(1)
    two_i = torch.arange(0, d_model, 2, dtype=torch.float64)
    angle = t / torch.pow(10000.0, two_i / d_model)
    pe = torch.zeros(max_len, d_model, dtype=torch.float64)
    pe[:, 0::2] = torch.sin(angle)
    pe[:, 1::2] = torch.cos(angle[:, : d_model // 2])
    return pe.to(torch.float32)


class HeadingTransformer(nn.Module):
    """DL2-DDR heading-increment regressor (DESIGN.md §1), Δψ in rad.

    ``e = sqrt(d_model) · Conv1d_k3(x) + PE`` (padding 1, in_channels → d_model; stride
    ``embed_stride``, 1 in the paper, > 1 shortens the sequence for fast CPU training), then
    ``n_layers`` ``nn.TransformerEncoderLayer`` (n_heads, ffn_dim, dropout, batch_first,
    post-norm: residual + LayerNorm), then the LAST time step through
    ``Linear(d_model, mlp_hidden) → ReLU → Dropout → Linear(mlp_hidden, 1)``.

    The positional encoding is an assumption: the paper scales the embedding by sqrt(d)
    but does not say which encoding follows; the fixed sinusoidal one of Vaswani et al.
    is the standard companion of that scaling. Windows may be at most ``max_len`` long.
    """

    pe: Tensor

    def __init__(self, config: TransformerConfig | None = None) -> None:
        super().__init__()
        self.config = cfg = config if config is not None else TransformerConfig()
        self.embed = nn.Conv1d(
            cfg.in_channels, cfg.d_model, kernel_size=3, padding=1, stride=cfg.embed_stride
        )
        self.register_buffer(
            "pe", sinusoidal_positional_encoding(cfg.max_len, cfg.d_model), persistent=False
        )
        self.layers = nn.ModuleList(
            nn.TransformerEncoderLayer(
                d_model=cfg.d_model,
                nhead=cfg.n_heads,
                dim_feedforward=cfg.ffn_dim,
                dropout=cfg.dropout,
                batch_first=True,
                norm_first=False,
            )
            for _ in range(cfg.n_layers)
        )
        self.head = nn.Sequential(
            nn.Linear(cfg.d_model, cfg.mlp_hidden),
            nn.ReLU(),
            nn.Dropout(cfg.dropout),
            nn.Linear(cfg.mlp_hidden, 1),
        )

    def embed_windows(self, x: Tensor) -> Tensor:
        """``(batch, channels, T) → (batch, T, d_model)``: ``sqrt(d) · Conv1d(x) + PE[:T]``."""
        n_t = x.shape[2]
        if n_t > self.config.max_len:
            raise ValueError(f"window of {n_t} samples exceeds max_len {self.config.max_len}")
        e: Tensor = self.embed(x).transpose(1, 2) * math.sqrt(self.config.d_model)
        return e + self.pe[: e.shape[1]]

    def forward(self, x: Tensor) -> Tensor:
        """``x`` (batch, channels, time) → heading increment Δψ (batch,) in rad."""
        _check_windows(x, self.config.in_channels)
        h = self.embed_windows(x)
        for layer in self.layers:
            h = layer(h)
        out: Tensor = self.head(h[:, -1, :])
        return out.squeeze(-1)


# --------------------------------------------------------------------------- losses


def _check_same_shape(pred: Tensor, target: Tensor) -> None:
    """Raise ``ValueError`` on a shape mismatch (no silent broadcasting)."""
    if pred.shape != target.shape:
        raise ValueError(f"pred {tuple(pred.shape)} and target {tuple(target.shape)} differ")


def speed_loss(pred: Tensor, target: Tensor) -> Tensor:
    """``L = mean((v̂ − v)²)`` in (m/s)²."""
    _check_same_shape(pred, target)
    return F.mse_loss(pred, target)


def direction_loss(pred: Tensor, target: Tensor) -> Tensor:
    """``L = mean(1 − ⟨û, u⟩)`` = mean(1 − cos Δ) for unit vectors (batch, 2); in [0, 2]."""
    _check_same_shape(pred, target)
    return torch.mean(1.0 - torch.sum(pred * target, dim=-1))


def heading_loss(pred: Tensor, target: Tensor) -> Tensor:
    """``L = mean((Δψ̂ − Δψ)²)`` in rad²."""
    _check_same_shape(pred, target)
    return F.mse_loss(pred, target)


# --------------------------------------------------------------------------- cost


def count_parameters(model: nn.Module) -> int:
    """Number of trainable parameters (buffers such as BN statistics excluded)."""
    return sum(p.numel() for p in model.parameters() if p.requires_grad)


def _sdpa_flops(
    query_shape: torch.Size,
    key_shape: torch.Size,
    value_shape: torch.Size,
    *args: Any,
    out_shape: Any = None,
    **kwargs: Any,
) -> int:
    """Attention matmuls ``QKᵀ`` and ``AV``: ``2·b·h·s_q·s_k·d + 2·b·h·s_q·s_k·d_v``."""
    b, h, s_q, d = query_shape
    s_k = key_shape[2]
    d_v = value_shape[3]
    return 2 * b * h * s_q * s_k * (d + d_v)


_CPU_FLOP_FORMULAS: dict[Any, Any] = {
    # FlopCounterMode knows the CUDA attention kernels but not the CPU flash kernel.
    torch.ops.aten._scaled_dot_product_flash_attention_for_cpu: _sdpa_flops,
}


def flops_per_window(model: nn.Module, window_samples: int, in_channels: int = 6) -> int:
    """FLOPs of one forward pass on one window: 2 × multiply-accumulates.

    Counted with ``torch.utils.flop_counter.FlopCounterMode`` on a batch of one zero window
    ``(1, in_channels, window_samples)``, in eval mode, with PyTorch's fused
    transformer fast path switched off so every matmul is visible: convolutions, linear
    layers (incl. attention projections) and the attention matmuls (the CPU flash kernel
    is counted with the standard SDPA formula). Batch norm, activations, softmax, pooling,
    residual additions and layer norm are not counted. The model's training mode is
    restored afterwards.
    """
    if window_samples < 1:
        raise ValueError(f"window_samples must be >= 1, got {window_samples}")
    param = next(model.parameters(), None)
    device = param.device if param is not None else torch.device("cpu")
    x = torch.zeros(1, in_channels, window_samples, device=device)
    was_training = model.training
    fastpath = torch.backends.mha.get_fastpath_enabled()
    model.eval()
    torch.backends.mha.set_fastpath_enabled(False)
    try:
        counter = FlopCounterMode(display=False, custom_mapping=_CPU_FLOP_FORMULAS)
        with torch.no_grad(), counter:
            model(x)
        return int(counter.get_total_flops())
    finally:
        torch.backends.mha.set_fastpath_enabled(fastpath)
        model.train(was_training)
