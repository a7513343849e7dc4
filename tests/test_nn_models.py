"""Tests of dogdr.nn.models: shapes, parameter counts by hand, seeds, losses, training, FLOPs."""

from __future__ import annotations

import json
import math
from collections.abc import Callable

import pytest

torch = pytest.importorskip("torch")

from dogdr.errors import DataError  # noqa: E402
from dogdr.nn.models import (  # noqa: E402
    STAGE_STRIDES,
    DirectionNet,
    HeadingTransformer,
    ResNet1d,
    ResNetConfig,
    SpeedNet,
    TransformerConfig,
    count_parameters,
    direction_loss,
    flops_per_window,
    heading_loss,
    sinusoidal_positional_encoding,
    speed_loss,
)

SMALL = ResNetConfig(width_multiplier=0.125)
TINY_TR = TransformerConfig(d_model=16, n_heads=2, n_layers=2, ffn_dim=32, mlp_hidden=16)


@pytest.fixture(autouse=True)
def _two_threads() -> None:
    torch.set_num_threads(2)


def resnet_params_by_hand(cfg: ResNetConfig) -> int:
    """Weights of every conv (no bias) and BN (γ, β) of the ResNet, from the layer shapes."""
    widths = cfg.scaled_widths()
    total = cfg.in_channels * widths[0] * cfg.stem_kernel + 2 * widths[0]  # stem conv + BN
    prev = widths[0]
    for width, n_blocks, stage_stride in zip(widths, cfg.blocks, STAGE_STRIDES, strict=True):
        for b in range(n_blocks):
            stride = stage_stride if b == 0 else 1
            total += prev * width * 3 + 2 * width  # conv1 + bn1
            total += width * width * 3 + 2 * width  # conv2 + bn2
            if stride != 1 or prev != width:
                total += prev * width + 2 * width  # 1x1 downsample conv + BN
            prev = width
    return total


def transformer_params_by_hand(cfg: TransformerConfig) -> int:
    """Embedding conv, per-layer attention/FFN/LayerNorms, and the MLP head."""
    d, f, h = cfg.d_model, cfg.ffn_dim, cfg.mlp_hidden
    embed = cfg.in_channels * d * 3 + d
    attention = (3 * d * d + 3 * d) + (d * d + d)  # in_proj (q, k, v) + out_proj
    ffn = (d * f + f) + (f * d + d)
    norms = 2 * (2 * d)
    head = (d * h + h) + (h + 1)
    return embed + cfg.n_layers * (attention + ffn + norms) + head


def windows(batch: int, n_t: int, channels: int = 6) -> torch.Tensor:
    return torch.randn(batch, channels, n_t)


# ------------------------------------------------------------------- shapes


@pytest.mark.parametrize("n_t", [100, 125])
def test_output_shapes_and_ranges(n_t: int) -> None:
    torch.manual_seed(0)
    x = windows(3, n_t)
    backbone = ResNet1d(SMALL)
    assert backbone(x).shape == (3, backbone.feature_dim)
    assert backbone.feature_dim == SMALL.scaled_widths()[3]

    speed = SpeedNet(SMALL)(x)
    assert speed.shape == (3,)
    assert bool(torch.all(speed >= 0.0))

    direction = DirectionNet(SMALL)(x)
    assert direction.shape == (3, 2)
    torch.testing.assert_close(torch.linalg.norm(direction, dim=1), torch.ones(3))

    dpsi = HeadingTransformer(TINY_TR)(x)
    assert dpsi.shape == (3,)
    assert bool(torch.all(torch.isfinite(dpsi)))


def test_bad_window_shapes_raise() -> None:
    with pytest.raises(ValueError, match="expected windows"):
        SpeedNet(SMALL)(torch.zeros(2, 5, 100))
    with pytest.raises(ValueError, match="max_len"):
        HeadingTransformer(TransformerConfig(max_len=50, n_layers=1))(torch.zeros(1, 6, 51))


# ------------------------------------------------------------------- parameter counts


def test_full_resnet_parameter_count_by_hand() -> None:
    full = ResNetConfig()
    assert full.scaled_widths() == (64, 128, 256, 512)
    n_full = count_parameters(ResNet1d(full))
    assert n_full == resnet_params_by_hand(full)

    quarter = ResNetConfig(width_multiplier=0.25)
    assert quarter.scaled_widths() == (16, 32, 64, 128)
    n_quarter = count_parameters(ResNet1d(quarter))
    assert n_quarter == resnet_params_by_hand(quarter)
    assert n_quarter < n_full / 10  # parameters scale ~ width²
    print(f"ResNet1d params: full {n_full}, 0.25 width {n_quarter}")


def test_heads_add_linear_parameters() -> None:
    dim = SMALL.scaled_widths()[3]
    n_backbone = count_parameters(ResNet1d(SMALL))
    assert count_parameters(SpeedNet(SMALL)) == n_backbone + dim + 1
    assert count_parameters(DirectionNet(SMALL)) == n_backbone + 2 * dim + 2


def test_width_multiplier_has_a_floor() -> None:
    assert ResNetConfig(width_multiplier=0.02).scaled_widths() == (4, 4, 5, 10)


@pytest.mark.parametrize("cfg", [TransformerConfig(), TINY_TR])
def test_transformer_parameter_count_by_hand(cfg: TransformerConfig) -> None:
    n = count_parameters(HeadingTransformer(cfg))
    assert n == transformer_params_by_hand(cfg)
    print(f"HeadingTransformer params ({cfg.d_model=}): {n}")


def test_transformer_layers_start_different() -> None:
    torch.manual_seed(0)
    model = HeadingTransformer(TINY_TR)
    w0 = model.layers[0].self_attn.in_proj_weight
    w1 = model.layers[1].self_attn.in_proj_weight
    assert not torch.equal(w0, w1)


def test_positional_encoding_values() -> None:
    pe = sinusoidal_positional_encoding(10, 8)
    torch.testing.assert_close(pe[0], torch.tensor([0.0, 1.0] * 4))
    t = torch.arange(10, dtype=torch.float32)
    torch.testing.assert_close(pe[:, 0], torch.sin(t))
    torch.testing.assert_close(pe[:, 7], torch.cos(t / 10000.0 ** (6 / 8)))


# ------------------------------------------------------------------- determinism


@pytest.mark.parametrize(
    "build",
    [lambda: SpeedNet(SMALL), lambda: DirectionNet(SMALL), lambda: HeadingTransformer(TINY_TR)],
)
def test_deterministic_under_seed(build: Callable[[], torch.nn.Module]) -> None:
    def make(seed: int) -> torch.nn.Module:
        torch.manual_seed(seed)
        model: torch.nn.Module = build()
        return model.eval()

    a, b, c = make(7), make(7), make(8)
    for pa, pb in zip(a.parameters(), b.parameters(), strict=True):
        assert torch.equal(pa, pb)
    pairs = zip(a.parameters(), c.parameters(), strict=True)
    assert any(not torch.equal(pa, pc) for pa, pc in pairs)

    torch.manual_seed(123)
    x = windows(4, 100)
    with torch.no_grad():
        ya, yb, yc = a(x), b(x), c(x)
    assert torch.equal(ya, yb)
    assert not torch.allclose(ya, yc)


# ------------------------------------------------------------------- losses


def test_direction_loss_by_hand() -> None:
    angles = torch.tensor([0.0, 0.7, -2.0, 3.0])
    u = torch.stack([torch.cos(angles), torch.sin(angles)], dim=1)
    opposite = -u
    orthogonal = torch.stack([-u[:, 1], u[:, 0]], dim=1)
    assert float(direction_loss(u, u)) == pytest.approx(0.0, abs=1e-6)
    assert float(direction_loss(u, opposite)) == pytest.approx(2.0, abs=1e-6)
    assert float(direction_loss(u, orthogonal)) == pytest.approx(1.0, abs=1e-6)
    # mixed batch: mean of (1 − cos) per row
    mixed = torch.cat([u[:1], opposite[1:2], orthogonal[2:]])
    assert float(direction_loss(u, mixed)) == pytest.approx((0.0 + 2.0 + 1.0 + 1.0) / 4, abs=1e-6)


def test_speed_and_heading_losses_are_mse() -> None:
    pred = torch.tensor([1.0, 2.0, 0.5])
    target = torch.tensor([1.5, 1.0, 0.5])
    expected = ((0.5**2) + (1.0**2) + 0.0) / 3
    assert float(speed_loss(pred, target)) == pytest.approx(expected)
    assert float(heading_loss(pred, target)) == pytest.approx(expected)


def test_losses_refuse_broadcasting() -> None:
    with pytest.raises(ValueError, match="differ"):
        speed_loss(torch.zeros(4), torch.zeros(4, 1))
    with pytest.raises(ValueError, match="differ"):
        direction_loss(torch.zeros(4, 2), torch.zeros(2))


# ------------------------------------------------------------------- training sanity


def test_speednet_learns_window_rms() -> None:
    torch.manual_seed(0)
    n_win, n_t = 64, 100
    amplitude = 0.5 + 2.5 * torch.rand(n_win, 1)
    t = torch.arange(n_t, dtype=torch.float32)
    phase = 2 * math.pi * torch.rand(n_win, 1)
    x = 0.3 * torch.randn(n_win, 6, n_t)
    x[:, 0, :] = amplitude * torch.sin(2 * math.pi * t / 25.0 + phase) + 0.1 * torch.randn(
        n_win, n_t
    )
    target = torch.sqrt(torch.mean(x[:, 0, :] ** 2, dim=1))

    model = SpeedNet(SMALL)
    optimiser = torch.optim.Adam(model.parameters(), lr=1e-2)
    losses: list[float] = []
    for _ in range(40):
        optimiser.zero_grad()
        loss = speed_loss(model(x), target)
        loss.backward()
        optimiser.step()
        losses.append(loss.item())
    final = sum(losses[-5:]) / 5
    assert final < 0.5 * losses[0]
    # and it beats predicting the mean speed, i.e. it uses the signal
    assert final < 0.5 * float(torch.var(target))
    print(f"SpeedNet RMS loss: first {losses[0]:.4f}, last-5 mean {final:.4f}, "
          f"var(target) {float(torch.var(target)):.4f}")


# ------------------------------------------------------------------- FLOPs


def test_flops_grow_with_window_and_width() -> None:
    small, wider = SpeedNet(SMALL), SpeedNet(ResNetConfig(width_multiplier=0.25))
    f100, f125 = flops_per_window(small, 100), flops_per_window(small, 125)
    assert 0 < f100 < f125
    assert flops_per_window(wider, 125) > 2 * f125
    tr = HeadingTransformer(TINY_TR)
    assert 0 < flops_per_window(tr, 50) < flops_per_window(tr, 100)


def test_flops_of_stem_conv_by_hand() -> None:
    stem_only = torch.nn.Conv1d(6, 8, kernel_size=7, stride=2, padding=3, bias=False)
    out_len = (125 + 2 * 3 - 7) // 2 + 1
    assert flops_per_window(stem_only, 125) == 2 * 6 * 8 * 7 * out_len


def test_transformer_flops_by_hand_include_attention() -> None:
    cfg, n_t = TINY_TR, 40
    d, f = cfg.d_model, cfg.ffn_dim
    per_layer = 2 * n_t * (3 * d * d + d * d + 2 * d * f) + 2 * 2 * n_t * n_t * d
    embed = 2 * n_t * cfg.in_channels * d * 3
    head = 2 * (d * cfg.mlp_hidden + cfg.mlp_hidden)
    model = HeadingTransformer(cfg).train()
    assert flops_per_window(model, n_t) == embed + cfg.n_layers * per_layer + head
    assert model.training  # mode restored


# ------------------------------------------------------------------- configs


def test_config_json_round_trip() -> None:
    rc = ResNetConfig(in_channels=9, widths=(8, 16, 32, 64), blocks=(1, 2, 3, 1),
                      width_multiplier=0.5, stem_kernel=5)
    rc_back = ResNetConfig.from_json(json.loads(json.dumps(rc.to_json())))
    assert rc_back == rc
    assert isinstance(rc_back.widths, tuple)
    tc = TransformerConfig(d_model=32, n_heads=8, dropout=0.2, max_len=256)
    assert TransformerConfig.from_json(json.loads(json.dumps(tc.to_json()))) == tc
    assert ResNetConfig.from_json({}) == ResNetConfig()


def test_bad_configs_raise_data_error() -> None:
    with pytest.raises(DataError, match="unknown"):
        ResNetConfig.from_json({"width": 2})
    with pytest.raises(DataError, match="width_multiplier"):
        ResNetConfig(width_multiplier=0.0)
    with pytest.raises(DataError, match="n_heads"):
        TransformerConfig(d_model=30, n_heads=4)
