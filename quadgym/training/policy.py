"""``ppo.policy_kwargs`` of a train config: SB3's ``MlpPolicy`` network and its Adam optimizer.

:class:`PolicyKwargsConfig` (with :class:`NetArchConfig` and :class:`OptimizerKwargsConfig`)
under SB3's own names; :meth:`PolicyKwargsConfig.to_sb3` gives the dict SB3 takes. Part of the
train config schema of :mod:`quadgym.training.settings`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Literal

from quadgym.config import check, check_number, from_dict

ACTIVATIONS = ("tanh", "relu", "elu", "leaky_relu", "gelu", "silu")


@dataclass(frozen=True)
class NetArchConfig:
    """Separate policy (``pi``) and value (``vf``) hidden layers (SB3 ``dict(pi=, vf=)``)."""

    pi: tuple[int, ...] = (64, 64)
    vf: tuple[int, ...] = (64, 64)

    def __post_init__(self) -> None:
        for name in ("pi", "vf"):
            layers = getattr(self, name)
            check(
                all(n >= 1 for n in layers),
                f"ppo.policy_kwargs.net_arch.{name}",
                "a list of positive layer sizes",
                list(layers),
            )


@dataclass(frozen=True)
class OptimizerKwargsConfig:
    """``optimizer_kwargs`` of SB3's policy for its Adam optimizer (names as in torch).

    ``eps`` is SB3's own choice for PPO (1e-5; SB3 drops it when any optimizer_kwargs are
    given, so it is spelled out here). ``fused``: torch's fused Adam kernel, one call per step
    for all parameters instead of a loop over them: the same update rule, ~0.8 ms less per
    2048-sample minibatch on a 64x64 MLP here (docs/results.md "Training speed").
    """

    eps: float = 1e-5
    fused: bool = False

    def __post_init__(self) -> None:
        check_number("ppo.policy_kwargs.optimizer_kwargs.eps", self.eps, gt=0)

    def to_sb3(self) -> dict[str, Any]:
        """Adam's keyword arguments (``fused`` only when on: off is torch's own default)."""
        return {"eps": self.eps, "fused": True} if self.fused else {"eps": self.eps}


@dataclass(frozen=True)
class PolicyKwargsConfig:
    """``policy_kwargs`` of the SB3 ``MlpPolicy`` (names as in SB3).

    ``net_arch``: a list (same hidden layers for the separate policy and value networks) or
    ``{pi: [...], vf: [...]}``; ``activation_fn``: a name in :data:`ACTIVATIONS`.
    """

    net_arch: Any = (64, 64)  # list[int] | NetArchConfig (converted in __post_init__)
    activation_fn: Literal["tanh", "relu", "elu", "leaky_relu", "gelu", "silu"] = "tanh"
    log_std_init: float = 0.0
    ortho_init: bool = True
    optimizer_kwargs: OptimizerKwargsConfig = field(default_factory=OptimizerKwargsConfig)

    def __post_init__(self) -> None:
        key = "ppo.policy_kwargs.net_arch"
        arch = self.net_arch
        if isinstance(arch, Mapping):
            arch = from_dict(NetArchConfig, arch, prefix=key)
        elif not isinstance(arch, NetArchConfig):
            check(
                isinstance(arch, (list, tuple))
                and all(isinstance(n, int) and not isinstance(n, bool) and n >= 1 for n in arch),
                key,
                "a list of positive layer sizes or {pi: [...], vf: [...]}",
                arch,
            )
            arch = tuple(arch)
        object.__setattr__(self, "net_arch", arch)
        check(
            math.isfinite(self.log_std_init),
            "ppo.policy_kwargs.log_std_init",
            "a finite number",
            self.log_std_init,
        )

    def to_sb3(self) -> dict[str, Any]:
        """The ``policy_kwargs`` dict SB3 takes (activation name -> torch class; the optimizer
        is torch's Adam as :class:`~quadgym.training.optim.EagerAdam` calls it)."""
        import torch.nn as nn

        from quadgym.training.optim import EagerAdam

        acts = {
            "tanh": nn.Tanh,
            "relu": nn.ReLU,
            "elu": nn.ELU,
            "leaky_relu": nn.LeakyReLU,
            "gelu": nn.GELU,
            "silu": nn.SiLU,
        }
        arch = self.net_arch
        net_arch = (
            {"pi": list(arch.pi), "vf": list(arch.vf)}
            if isinstance(arch, NetArchConfig)
            else list(arch)
        )
        return {
            "net_arch": net_arch,
            "activation_fn": acts[self.activation_fn],
            "log_std_init": self.log_std_init,
            "ortho_init": self.ortho_init,
            "optimizer_class": EagerAdam,
            "optimizer_kwargs": self.optimizer_kwargs.to_sb3(),
        }


__all__ = ["ACTIVATIONS", "NetArchConfig", "OptimizerKwargsConfig", "PolicyKwargsConfig"]
