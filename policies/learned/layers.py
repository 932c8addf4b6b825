"""The detector's two building blocks that differ from torch's stock modules, both for CPU speed.

`Conv3d` makes PyTorch use oneDNN where its dispatch heuristic would not; `PointwiseMLP` is the
authors' shared MLP (1x1 convolutions with BatchNorm and ReLU) in channels-last form, one matrix
product per layer, with each BatchNorm folded into its Linear at inference. Both compute what the
stock modules compute, to float32 rounding (tests/policies/learned/test_layers.py).
"""

from __future__ import annotations

import itertools
from typing import cast

import torch
from torch import nn


class Conv3d(nn.Conv3d):
    """`nn.Conv3d` that runs oneDNN for float32 on CPU at every batch size.

    PyTorch's dispatch heuristic sends a batch-1 input whose N * C * X * Y is at most 20,480 (the
    4-channel stem, the 16- to 64-channel levels) to its reference kernel `slow_conv3d`, measured
    5 to 30x slower here than oneDNN on the same input.
    """

    def forward(self, input: torch.Tensor) -> torch.Tensor:
        onednn = input.device.type == "cpu" and input.dtype == torch.float32 and self.padding_mode == "zeros"
        if onednn and not isinstance(self.padding, str) and torch.backends.mkldnn.is_available():
            return torch.mkldnn_convolution(
                input, self.weight, self.bias, self.padding, self.stride, self.dilation, self.groups
            )
        return super().forward(input)


class PointwiseMLP(nn.Module):
    """(..., C_in) -> (..., C_out): Linear, BatchNorm and ReLU per layer, applied to every row.

    Training normalises over all rows (as BatchNorm over a 1x1 convolution's batch and positions);
    in eval mode each layer is one matrix product with the BatchNorm folded into weight and bias,
    then the bias and ReLU in place: a pass over the activations fewer than BatchNorm, and faster
    than `addmm`, which first copies the broadcast bias into its output.
    """

    def __init__(self, channels: tuple[int, ...]) -> None:
        super().__init__()
        pairs = list(itertools.pairwise(channels))
        self.linears = nn.ModuleList(nn.Linear(a, b, bias=False) for a, b in pairs)
        self.norms = nn.ModuleList(nn.BatchNorm1d(b) for _, b in pairs)

    def layers(self) -> list[tuple[nn.Linear, nn.BatchNorm1d]]:
        """The (Linear, BatchNorm) pairs, in order."""
        pairs = zip(self.linears, self.norms, strict=True)
        return [(cast(nn.Linear, linear), cast(nn.BatchNorm1d, norm)) for linear, norm in pairs]

    def folded(self) -> list[tuple[torch.Tensor, torch.Tensor]]:
        """Each layer's eval (weight (C_out, C_in), bias (C_out,)) with its BatchNorm folded in."""
        return [fold(linear, norm) for linear, norm in self.layers()]

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if self.training or any(norm.running_var is None for _, norm in self.layers()):
            lead = x.shape[:-1]
            x = x.reshape(-1, x.shape[-1])
            for linear, norm in self.layers():
                x = norm(linear(x)).relu_()
            return x.reshape(*lead, x.shape[-1])
        return run_folded(x, self.folded())


def fold(linear: nn.Linear, norm: nn.BatchNorm1d) -> tuple[torch.Tensor, torch.Tensor]:
    """A Linear followed by an eval BatchNorm as one affine map: weight (H, C), bias (H,)."""
    if norm.running_var is None or norm.running_mean is None:
        raise ValueError("fold needs a BatchNorm that tracks running statistics")
    scale = norm.weight * torch.rsqrt(norm.running_var + norm.eps)
    shift = norm.running_mean if linear.bias is None else norm.running_mean - linear.bias
    return linear.weight * scale[:, None], norm.bias - shift * scale


def run_folded(x: torch.Tensor, layers: list[tuple[torch.Tensor, torch.Tensor]]) -> torch.Tensor:
    """(..., C_in) -> (..., C_out) through folded layers (`PointwiseMLP.folded`), each a product,
    the bias and ReLU in place."""
    lead = x.shape[:-1]
    x = x.reshape(-1, x.shape[-1])
    for weight, bias in layers:
        x = (x @ weight.T).add_(bias).relu_()
    return x.reshape(*lead, x.shape[-1])


def pointwise_head(cin: int, hidden: tuple[int, ...], cout: int) -> nn.Sequential:
    """(..., cin) -> (..., cout): a `PointwiseMLP` then a plain Linear (the authors' head shape)."""
    return nn.Sequential(PointwiseMLP((cin, *hidden)), nn.Linear(hidden[-1], cout))
