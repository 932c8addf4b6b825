"""The fast layers compute what torch's stock modules compute, forward and backward."""

from __future__ import annotations

import pytest
import torch
from torch import nn

from policies.learned.layers import Conv3d, PointwiseMLP, fold


def test_conv3d_matches_the_stock_convolution_at_batch_one() -> None:
    torch.manual_seed(0)
    fast = Conv3d(4, 8, 3, stride=2, padding=1, bias=True)
    stock = nn.Conv3d(4, 8, 3, stride=2, padding=1, bias=True)
    stock.load_state_dict(fast.state_dict())
    x = torch.randn(1, 4, 16, 16, 10, requires_grad=True)
    y_fast, y_stock = fast(x), stock(x)
    torch.testing.assert_close(y_fast, y_stock, atol=1e-5, rtol=1e-5)
    g_fast = torch.autograd.grad(y_fast.square().sum(), (x, fast.weight))
    g_stock = torch.autograd.grad(y_stock.square().sum(), (x, stock.weight))
    for a, b in zip(g_fast, g_stock, strict=True):
        torch.testing.assert_close(a, b, atol=1e-4, rtol=1e-4)
    assert fast.double()(x.double()).dtype == torch.float64  # other dtypes take the stock path


def _conv_reference(mlp: PointwiseMLP) -> nn.Sequential:
    """The same layers as 1x1 Conv1d + BatchNorm1d + ReLU over (B, C, N), the authors' layout."""
    layers: list[nn.Module] = []
    for linear, norm in mlp.layers():
        conv = nn.Conv1d(linear.in_features, linear.out_features, 1, bias=False)
        conv.weight.data = linear.weight.data[..., None].clone()
        bn = nn.BatchNorm1d(norm.num_features)
        bn.load_state_dict(norm.state_dict())
        layers += [conv, bn, nn.ReLU()]
    return nn.Sequential(*layers)


def test_pointwise_mlp_is_a_shared_mlp_in_training_and_folds_batchnorm_in_eval() -> None:
    torch.manual_seed(1)
    mlp = PointwiseMLP((3, 16, 32))
    x = torch.randn(2, 50, 7, 3)  # any leading dimensions
    reference = _conv_reference(mlp)
    columns = x.reshape(2, -1, 3).transpose(1, 2)  # (B, C, N)
    torch.testing.assert_close(mlp(x), reference(columns).transpose(1, 2).reshape(2, 50, 7, 32))
    for _ in range(3):  # both update their running statistics alike
        mlp(x)
        reference(columns)
    mlp.eval()
    reference.eval()
    torch.testing.assert_close(mlp(x), reference(columns).transpose(1, 2).reshape(2, 50, 7, 32))


def test_fold_keeps_a_linear_bias_and_refuses_a_norm_without_statistics() -> None:
    torch.manual_seed(2)
    linear, norm = torch.nn.Linear(4, 6), torch.nn.BatchNorm1d(6)
    x = torch.randn(20, 4)
    norm(linear(x))  # running statistics away from their initial values
    norm.eval()
    weight, bias = fold(linear, norm)
    torch.testing.assert_close(x @ weight.T + bias, norm(linear(x)))
    with pytest.raises(ValueError, match="running statistics"):
        fold(linear, torch.nn.BatchNorm1d(6, track_running_stats=False))
