"""ONNX export of a trained SB3 PPO run: normalization + actor mean + clipping in one graph.

The graph computes exactly what :class:`quadgym.evaluation.agents.PPOAgent` does::

    z = clip((obs - mean) / sqrt(var + epsilon), -clip_obs, clip_obs)   # float64, VecNormalize
    a = clip(action_net(mlp_extractor.forward_actor(features(float32(z)))), -1, 1)

(SB3 ``predict(deterministic=True)`` of a Gaussian policy is the mean action, clipped to the
action space.) The normalization runs in float64 like ``ObsNormalizer``, so the graph matches
SB3 to float32 rounding of the MLP. Anchor: SB3 docs, "Exporting models" (ONNX).
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from quadgym.export.extract import (
    ExportError,
    check_gaussian_actor,
    check_out_parent,
    load_policy,
    matched_actions,
    quadgym_version,
    sb3_actions,
    verification_observations,
    write_files,
)
from quadgym.export.runtime import OnnxPolicy, sidecar_path
from quadgym.export.sidecar import build_sidecar

__all__ = [
    "ExportError",
    "ExportResult",
    "export_policy",
    "sb3_actions",
    "verification_observations",
]

INPUT_NAME = "obs"
OUTPUT_NAME = "actions"
DEFAULT_OPSET = 17


@dataclass(frozen=True)
class ExportResult:
    """What :func:`export_policy` wrote and how well the graph matched SB3."""

    onnx_path: Path
    sidecar_path: Path
    max_abs_diff: float  # onnxruntime vs SB3 predict on the verification observations
    verified_samples: int
    sidecar: dict[str, Any]


def _actor_module(policy, normalizer):
    """A ``torch.nn.Module``: raw float32 observations -> clipped deterministic actions."""
    import torch
    from stable_baselines3.common.policies import BaseModel

    check_gaussian_actor(policy)

    class DeterministicActor(torch.nn.Module):
        def __init__(self) -> None:
            super().__init__()
            self.policy = policy
            self.normalize = normalizer is not None
            if self.normalize:
                std = np.sqrt(normalizer.var + normalizer.epsilon)  # as ObsNormalizer
                self.register_buffer("mean", torch.as_tensor(normalizer.mean, dtype=torch.float64))
                self.register_buffer("std", torch.as_tensor(std, dtype=torch.float64))
                self.clip = float(normalizer.clip_obs)

        def forward(self, obs):
            x = obs
            if self.normalize:
                z = (obs.to(torch.float64) - self.mean) / self.std
                x = torch.clamp(z, -self.clip, self.clip).to(torch.float32)
            feats = BaseModel.extract_features(self.policy, x, self.policy.pi_features_extractor)
            latent = self.policy.mlp_extractor.forward_actor(feats)
            return torch.clamp(self.policy.action_net(latent), -1.0, 1.0)

    return DeterministicActor().eval()


def _to_onnx(module, obs_dim: int, opset: int) -> bytes:
    """Serialize ``module`` (batch axis dynamic) and check it with ``onnx.checker``."""
    import onnx
    import torch

    buf = io.BytesIO()
    with warnings.catch_warnings(), torch.no_grad():
        # The TorchScript exporter is deprecated in favour of the torch.export one, which needs
        # the extra onnxscript package; for a plain MLP both give the same graph.
        warnings.simplefilter("ignore", DeprecationWarning)
        torch.onnx.export(
            module,
            (torch.zeros(1, obs_dim, dtype=torch.float32),),
            buf,
            dynamo=False,
            input_names=[INPUT_NAME],
            output_names=[OUTPUT_NAME],
            dynamic_axes={INPUT_NAME: {0: "batch"}, OUTPUT_NAME: {0: "batch"}},
            opset_version=opset,
        )
    blob = buf.getvalue()
    onnx.checker.check_model(onnx.load_from_string(blob), full_check=True)
    return blob


def _check_out(out: Path) -> None:
    """Refuse an ``--out`` that cannot be an ONNX file before any work is done."""
    if out.suffix != ".onnx":
        raise ExportError(f"--out {str(out)!r}: must end in .onnx (the sidecar gets .json)")
    if out.is_dir():
        raise ExportError(f"--out {str(out)!r}: is a directory; name a file such as policy.onnx")
    check_out_parent(out)


def export_policy(
    run: str | os.PathLike,
    out: str | os.PathLike,
    best: bool = False,
    opset: int = DEFAULT_OPSET,
    verify_samples: int = 256,
    seed: int = 0,
) -> ExportResult:
    """Export the run's deterministic policy to ``out`` (``.onnx``) plus its ``.json`` sidecar.

    Args:
        run: run directory, its ``best/`` or a model ``.zip``
            (:func:`~quadgym.runs.resolve_run`); ``config.yaml`` is required.
        out: the ``.onnx`` path; the sidecar is written next to it (``policy.json``).
        best: export ``best/best_model.zip``.
        opset: ONNX opset version.
        verify_samples: observations (from a short rollout) on which onnxruntime must match
            SB3's ``predict`` to ``VERIFY_TOL``; nothing is written otherwise.
        seed: reset seed of that rollout.

    Raises:
        FileNotFoundError: the run has no model (message from ``resolve_run``).
        ExportError: no config.yaml, a bad ``out``, an unsupported policy, a failed check.
    """
    out = Path(out)
    _check_out(out)
    loaded = load_policy(run, best)
    agent = loaded.agent
    blob = _to_onnx(_actor_module(agent.model.policy, agent.normalizer), loaded.obs_dim, opset)
    artifact = {
        "onnx_file": out.name,
        "onnx_sha256": hashlib.sha256(blob).hexdigest(),
        "opset": int(opset),
        "input": {"name": INPUT_NAME, "shape": ["batch", loaded.obs_dim], "dtype": "float32"},
        "output": {"name": OUTPUT_NAME, "shape": ["batch", 4], "dtype": "float32"},
    }
    sidecar = build_sidecar(
        loaded.env,
        artifact=artifact,
        normalizer=agent.normalizer,
        source=loaded.source,
        version=quadgym_version(),
    )
    loaded.env.close()
    obs = verification_observations(agent, agent.task_config, verify_samples, seed)
    diff = _verify(blob, sidecar, obs, sb3_actions(agent, obs))
    meta = (json.dumps(sidecar, indent=2) + "\n").encode("utf-8")
    write_files([(out, blob), (sidecar_path(out), meta)])
    return ExportResult(out, sidecar_path(out), diff, len(obs), sidecar)


def _verify(blob: bytes, sidecar: dict[str, Any], obs: np.ndarray, expected: np.ndarray) -> float:
    """Max |onnxruntime - SB3| over ``obs``; ExportError above ``VERIFY_TOL``."""
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "policy.onnx"
        path.write_bytes(blob)
        sidecar_path(path).write_text(json.dumps(sidecar), encoding="utf-8")
        got = OnnxPolicy(path).act(obs)
    return matched_actions(got, expected, "onnxruntime")
