"""A shared point MLP followed by a max-pool, whose backward visits only the points that won the pool.

ScoreNet pools 64 channels over the 64 points nearest the grasp; the gradient of the pooled
feature reaches one point per channel, so typically a third to a half of the points carry any
gradient (the shipped ScoreNet on csjo_refine's scene: 34 to 53 %), and the rest would be
multiplied back through every layer to give zeros. The backward runs the layers backwards on the
winning points alone. Each point's MLP is independent of the others,
so this is autograd's gradient but for exact ties: where several points hold a channel's maximum,
one of them takes its whole gradient (torch's `amax` splits it). For a point repeated in a crop
drawn with replacement that is the same gradient (the copies have the same Jacobian); distinct
points tying exactly in a positive activation do not occur in practice, and a channel whose
maximum is 0 after its ReLU passes no gradient either way.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import torch

Layers = Sequence[tuple[torch.Tensor, torch.Tensor]]


class _PooledMLP(torch.autograd.Function):
    @staticmethod
    def forward(
        ctx: Any, first: torch.Tensor, valid: torch.Tensor | None, layers: Layers, last: torch.Tensor
    ) -> torch.Tensor:
        b, k, c1 = first.shape
        hidden = [first.reshape(b * k, c1).relu()]
        for weight, bias in layers:
            hidden.append((hidden[-1] @ weight.T).add_(bias).relu_())
        x = (hidden[-1] @ last.T).reshape(b, k, -1)
        if valid is not None:
            x.masked_fill_(~valid[..., None], -torch.inf)
        pooled, winner = x.max(dim=1)
        ctx.save_for_backward(winner, *hidden)
        ctx.layers, ctx.last, ctx.points = layers, last, k
        return pooled

    @staticmethod
    def backward(ctx: Any, *grad_outputs: torch.Tensor) -> tuple[torch.Tensor | None, ...]:
        (grad,) = grad_outputs  # (B, C)
        winner, *hidden = ctx.saved_tensors  # (B, C); each layer's output (B * K, C_i)
        (b, channels), k = grad.shape, ctx.points
        flat = (winner + k * torch.arange(b)[:, None]).flatten()  # (B * C,) each winner's row
        won = torch.zeros(b * k, dtype=torch.bool)
        won[flat] = True
        rows = torch.nonzero(won).flatten()  # (P,) the rows that won any channel
        place = torch.cumsum(won, 0) - 1  # a winning row's index among `rows`
        g = torch.zeros(len(rows), channels, dtype=grad.dtype)
        g[place[flat], torch.arange(channels).repeat(b)] = grad.flatten()
        g = g @ ctx.last
        for (weight, _), output in zip(reversed(ctx.layers), reversed(hidden[1:]), strict=True):
            g = (g * (output[rows] > 0)) @ weight
        grad_first = torch.zeros_like(hidden[0])
        grad_first[rows] = g * (hidden[0][rows] > 0)
        return grad_first.reshape(b, k, -1), None, None, None


def pooled_mlp(
    first: torch.Tensor, layers: Layers, last: torch.Tensor, valid: torch.Tensor | None = None
) -> torch.Tensor:
    """(B, C) max over points of relu(first) -> hidden layers -> last, before the last layer's bias.

    `first` (B, K, C1) is the first layer's pre-activation (differentiable), `layers` the folded
    hidden (weight (C_out, C_in), bias (C_out,)) each followed by a ReLU, `last` (C, C_L) the last
    layer's weight, `valid` (B, K) which points may win (a channel with none pools to -inf). The
    weights are constants: the gradient goes to `first` only.
    """
    return _PooledMLP.apply(first, valid, layers, last)
