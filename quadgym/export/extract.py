"""What every export format reads from a run: the checked policy, its layers, its normalization.

Both :mod:`quadgym.export.onnx_export` and :mod:`quadgym.export.c_export` start from
:func:`load_policy` (run directory -> SB3 PPO agent checked against its training env, plus the
sidecar's ``source``), verify against :func:`sb3_actions` on :func:`verification_observations`
to :data:`VERIFY_TOL` (:func:`matched_actions`) and write with :func:`write_files`.
:func:`actor_layers` reads the deterministic actor as plain float32 dense layers for code
generators; :func:`apply_activation` evaluates their activations in NumPy, so a generator's
arithmetic can be checked against SB3 before anything is written.

The deterministic actor (SB3 ``MlpPolicy`` with a Gaussian head; SB3 docs, "Exporting models")::

    z = clip((obs - mean) / sqrt(var + epsilon), -clip_obs, clip_obs)   # VecNormalize
    a = clip(action_net(mlp_extractor.policy_net(z)), -1, 1)            # predict(deterministic)
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from quadgym.files import atomic_write_bytes

# SB3 MlpPolicy activations quadgym configs allow (ppo.policy_kwargs.activation_fn), by the
# torch class name; each has a closed form the code generators write (torch.nn docs).
ACTIVATIONS = {
    "Tanh": "tanh",
    "ReLU": "relu",
    "ELU": "elu",  # x > 0 ? x : alpha * (exp(x) - 1)
    "LeakyReLU": "leaky_relu",  # x > 0 ? x : negative_slope * x
    "GELU": "gelu",  # 0.5 x (1 + erf(x / sqrt 2)) (approximate="none" only)
    "SiLU": "silu",  # x / (1 + exp(-x))
}


# Largest |exported - SB3 predict| action difference an export accepts (float32 rounding of
# the MLP; onnx_export and c_export check against it before anything is written).
VERIFY_TOL = 1e-5


class ExportError(ValueError):
    """The run cannot be exported as asked (the message names what and why)."""


@dataclass(frozen=True)
class Dense:
    """One layer ``y = act(W x + b)`` of the actor; ``act`` is a name in :data:`ACTIVATIONS`
    values or ``"identity"``; ``alpha`` is ELU's alpha or LeakyReLU's negative slope."""

    weight: np.ndarray  # (out, in) float32, as torch.nn.Linear
    bias: np.ndarray  # (out,) float32
    activation: str
    alpha: float = 0.0


@dataclass
class LoadedPolicy:
    """A run ready to export: the agent, its files, a 1-env training env and the source."""

    agent: Any  # quadgym.evaluation.PPOAgent
    files: Any  # quadgym.runs.RunFiles
    env: Any  # QuadVectorEnv(num_envs=1) of the training config
    source: dict[str, Any]

    @property
    def obs_dim(self) -> int:
        """Number of observation entries."""
        return len(self.env.observation_names)


def load_policy(run: str | os.PathLike, best: bool = False) -> LoadedPolicy:
    """Load ``run`` (a run directory, its ``best/`` or a model ``.zip``) for export.

    Raises:
        FileNotFoundError: the run has no model (message from ``resolve_run``).
        ExportError: no config.yaml, statistics or a policy that cannot be exported.
    """
    from quadgym.envs.vector import QuadVectorEnv
    from quadgym.evaluation.agents import PPOAgent
    from quadgym.runs.files import resolve_run
    from quadgym.tasks import get_task

    files = resolve_run(run, best)
    if files.config is None:
        raise ExportError(
            f"{files.run_dir}: no config.yaml; the observation layout and action mode of the "
            "policy are unknown, so it cannot be exported"
        )
    try:
        agent = PPOAgent.from_run(run, best)
    except ValueError as exc:  # statistics that do not fit the policy
        raise ExportError(str(exc)) from exc
    rows = get_task(agent.task_config.task).episode_rows(agent.task_config)
    env = QuadVectorEnv(num_envs=rows, config=agent.task_config, vehicle=agent.vehicle)
    try:
        agent.check(env)
    except ValueError as exc:
        raise ExportError(f"{files.model}: {exc}") from exc
    check_gaussian_actor(agent.model.policy)
    source = {
        "run_dir": str(files.run_dir),
        "model": str(files.model),
        "best": bool(files.best),
        "num_timesteps": int(agent.model.num_timesteps),
    }
    return LoadedPolicy(agent, files, env, source)


def check_gaussian_actor(policy) -> None:
    """ExportError unless the deterministic action is the clipped Gaussian mean in [-1, 1]."""
    from stable_baselines3.common.distributions import (
        DiagGaussianDistribution,
        StateDependentNoiseDistribution,
    )

    dist = getattr(policy, "action_dist", None)
    if not isinstance(dist, (DiagGaussianDistribution, StateDependentNoiseDistribution)):
        raise ExportError(f"only Gaussian PPO policies can be exported, got {type(dist).__name__}")
    if getattr(policy, "squash_output", False):
        raise ExportError("policies with squashed (tanh) outputs are not supported")
    low, high = policy.action_space.low, policy.action_space.high
    if not (np.all(low == -1.0) and np.all(high == 1.0)):
        raise ExportError(f"the action space must be [-1, 1], got [{low}, {high}]")


def actor_layers(policy) -> list[Dense]:
    """The actor ``mlp_extractor.policy_net`` + ``action_net`` as float32 dense layers.

    Raises:
        ExportError: a features extractor other than SB3's flatten, a module other than
            Linear and a supported activation, or non-finite weights.
    """
    import torch
    from stable_baselines3.common.torch_layers import FlattenExtractor

    if not isinstance(policy.pi_features_extractor, FlattenExtractor):
        name = type(policy.pi_features_extractor).__name__
        raise ExportError(f"policy features extractor {name} is not supported (MlpPolicy only)")
    mods = [*policy.mlp_extractor.policy_net, policy.action_net]
    layers: list[Dense] = []
    for i, mod in enumerate(mods):
        if isinstance(mod, torch.nn.Linear):
            w = mod.weight.detach().cpu().numpy().astype(np.float32)
            b = mod.bias.detach().cpu().numpy() if mod.bias is not None else np.zeros(len(w))
            layers.append(Dense(w, b.astype(np.float32), "identity"))
        elif layers and layers[-1].activation == "identity" and i < len(mods) - 1:
            act, alpha = _activation(mod)
            layers[-1] = Dense(layers[-1].weight, layers[-1].bias, act, alpha)
        else:
            raise ExportError(
                f"policy layer {i} ({type(mod).__name__}) is not supported: the actor must be "
                "Linear layers, each followed by one activation"
            )
    for i, layer in enumerate(layers):
        if not (np.isfinite(layer.weight).all() and np.isfinite(layer.bias).all()):
            raise ExportError(f"policy layer {i} has NaN or inf weights")
    return layers


def _activation(mod) -> tuple[str, float]:
    """``(name, alpha)`` of a torch activation module; ExportError if it is not supported."""
    cls = type(mod).__name__
    if cls not in ACTIVATIONS or (cls == "GELU" and mod.approximate != "none"):
        allowed = ", ".join(ACTIVATIONS.values())
        raise ExportError(
            f"ppo.policy_kwargs.activation_fn: {cls} cannot be exported (allowed: {allowed})"
        )
    alpha = {"ELU": "alpha", "LeakyReLU": "negative_slope"}.get(cls)
    return ACTIVATIONS[cls], float(getattr(mod, alpha)) if alpha else 0.0


def apply_activation(x: np.ndarray, name: str, alpha: float = 0.0) -> np.ndarray:
    """The activation ``name`` (``actor_layers`` naming) on ``x``, in x's dtype."""
    from scipy.special import erf

    if name == "identity":
        return x
    if name == "tanh":
        return np.tanh(x)
    if name == "relu":
        return np.maximum(x, 0)
    if name == "elu":
        return np.where(x > 0, x, alpha * np.expm1(np.minimum(x, 0)))
    if name == "leaky_relu":
        return np.where(x > 0, x, alpha * x)
    if name == "gelu":
        return 0.5 * x * (1 + erf(x / np.sqrt(2)))
    if name == "silu":
        return x / (1 + np.exp(-x))
    raise ValueError(f"unknown activation {name!r}")


def verification_observations(agent, config, n: int = 256, seed: int = 0) -> np.ndarray:
    """``n`` raw observations from a short rollout of ``agent`` (64 envs, autoreset)."""
    from quadgym.envs.vector import QuadVectorEnv

    envs = min(64, n)
    env = QuadVectorEnv(num_envs=envs, config=config, vehicle=getattr(agent, "vehicle", None))
    obs, _ = env.reset(seed=seed)
    out = [obs]
    while sum(len(o) for o in out) < n:
        obs, *_ = env.step(agent.act(obs, env))
        out.append(obs)
    env.close()
    return np.concatenate(out)[:n]


def sb3_actions(agent, obs: np.ndarray) -> np.ndarray:
    """SB3's deterministic ``predict`` after the saved normalization (what PPOAgent does)."""
    x = obs if agent.normalizer is None else agent.normalizer(obs)
    actions, _ = agent.model.predict(x, deterministic=True)
    return np.asarray(actions, dtype=np.float32)


def matched_actions(got: np.ndarray, expected: np.ndarray, what: str) -> float:
    """Largest ``|got - expected|`` action difference (0 for no observations); ExportError
    naming ``what`` (``"onnxruntime"``) above ``VERIFY_TOL``, so nothing is written."""
    diff = float(np.max(np.abs(got - expected))) if len(expected) else 0.0
    if not diff <= VERIFY_TOL:
        raise ExportError(f"{what} differs from SB3 predict by {diff:.3g} > {VERIFY_TOL}")
    return diff


def check_out_parent(out: Path) -> None:
    """Refuse an ``--out`` below a file: its nearest existing ancestor must be a directory."""
    parent = next((p for p in out.absolute().parents if p.exists()), None)
    if parent is not None and not parent.is_dir():
        raise ExportError(f"--out {str(out)!r}: {str(parent)!r} is not a directory")


def write_files(files: list[tuple[Path, bytes]], arg: str = "--out") -> None:
    """Write each ``(path, data)`` atomically; on a failure the ones already written, and the
    directories made for them, are removed again (nothing half-written stays behind)."""
    written: list[Path] = []
    made = [p for p in {path.parent.absolute() for path, _ in files} if not p.exists()]
    made = sorted({q for p in made for q in (p, *p.parents) if not q.exists()}, reverse=True)
    try:
        for path, data in files:
            try:
                atomic_write_bytes(path, data)
            except OSError as exc:
                raise ExportError(
                    f"{arg} {str(path)!r}: cannot write ({exc.strerror or exc})"
                ) from exc
            written.append(path)
    except BaseException:
        for path in written:
            path.unlink(missing_ok=True)
        for d in made:  # deepest first
            if d.is_dir() and not any(d.iterdir()):
                d.rmdir()
        raise


def quadgym_version() -> str:
    """The exporting quadgym's version (for the sidecar)."""
    import quadgym

    return quadgym.__version__
