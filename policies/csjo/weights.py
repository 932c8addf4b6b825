"""ContactNet and ScoreNet weights files: saved with their config, loaded with `weights_only=True`.

Same format and failure messages as the detector's (`policies.learned.checkpoint`): a missing,
truncated or mismatched file is a `WeightsError` naming it. Shipped ones live in
`policies/csjo/weights/<net>.pt`.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path
from typing import Any, Literal

from torch import nn

from policies.csjo.contactnet import ContactNet, ContactNetConfig
from policies.csjo.scorenet import ScoreNet, ScoreNetConfig
from policies.learned.checkpoint import WEIGHTS_FORMAT, WeightsError, atomic_save, load_file

NetName = Literal["contactnet", "scorenet"]
NETS: tuple[NetName, ...] = ("contactnet", "scorenet")


def shipped_path(net: NetName) -> Path:
    """Where the shipped weights of `net` live in the installed package."""
    return Path(str(resources.files("policies.csjo") / "weights" / f"{net}.pt"))


def save_net(model: ContactNet | ScoreNet, path: Path, extra: dict[str, Any] | None = None) -> None:
    net = "contactnet" if isinstance(model, ContactNet) else "scorenet"
    atomic_save(
        {"format": WEIGHTS_FORMAT, "net": net, "config": model.config.to_json(),
         "state_dict": model.state_dict(), **(extra or {})},
        path,
    )  # fmt: skip


def _config(net: NetName, stored: dict[str, Any]) -> ContactNetConfig | ScoreNetConfig:
    if net == "contactnet":
        return ContactNetConfig(**stored)
    fields: dict[str, Any] = {k: tuple(v) if isinstance(v, list) else v for k, v in stored.items()}
    return ScoreNetConfig(**fields)


def load_net(net: NetName, path: Path | None = None) -> nn.Module:
    """The `net` stored in `path` (default: the shipped one), in eval mode."""
    path = path or shipped_path(net)
    if not path.is_file() and path == shipped_path(net):
        raise WeightsError(
            f"the {net} weights are not shipped in this install ({path}); train them with "
            f"`graspbench train {net} --out runs/{net}` and then `graspbench train ship --out "
            f"runs/{net} --name {net}`"
        )
    value = load_file(path, f"{net} weights")
    if value.get("net") != net:
        raise WeightsError(f"{path} holds {value.get('net', 'no net')!r} weights, not {net}")
    try:
        config = _config(net, value["config"])
        model: nn.Module = ContactNet(config) if net == "contactnet" else ScoreNet(config)  # type: ignore[arg-type]
        model.load_state_dict(value["state_dict"])
    except (KeyError, ValueError, TypeError, RuntimeError) as exc:
        raise WeightsError(
            f"{net} weights {path} do not fit the network ({exc}); they were saved by another "
            "version: retrain or use matching weights"
        ) from exc
    return model.eval()
