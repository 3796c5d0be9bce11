"""C export of a trained SB3 PPO run: ``quadgym_policy.h/.c`` plus the JSON sidecar.

The run is read exactly as for ONNX (:func:`quadgym.export.extract.load_policy`); the actor's
dense layers (:func:`~quadgym.export.extract.actor_layers`) and the folded normalization
(:class:`~quadgym.export.c_source.FoldedNormalization`) are written as C99 by
:mod:`quadgym.export.c_source`. Before anything is written, the same arithmetic in NumPy
float32 must match SB3's ``predict`` to :data:`~quadgym.export.extract.VERIFY_TOL` on
observations of a short flight; the tests compile the C and compare it with onnxruntime.
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from quadgym.export.c_source import (
    FUNCTION_NAME,
    HEADER_NAME,
    SOURCE_NAME,
    FoldedNormalization,
    render_header,
    render_source,
)
from quadgym.export.extract import (
    ExportError,
    actor_layers,
    apply_activation,
    check_out_parent,
    load_policy,
    matched_actions,
    quadgym_version,
    sb3_actions,
    verification_observations,
    write_files,
)
from quadgym.export.sidecar import build_sidecar

C_SIDECAR_FORMAT = "quadgym-c-policy"
SIDECAR_NAME = "policy.json"


@dataclass(frozen=True)
class CExportResult:
    """What :func:`export_c` wrote and how well its arithmetic matched SB3."""

    header_path: Path
    source_path: Path
    sidecar_path: Path
    max_abs_diff: float  # NumPy mirror of the C code vs SB3 predict
    verified_samples: int
    n_params: int
    sidecar: dict[str, Any]


def _check_out_dir(out: Path) -> None:
    """Refuse an ``--out`` that cannot be the output directory before any work is done."""
    if out.suffix in (".onnx", ".c", ".h", ".json"):
        raise ExportError(
            f"--out {str(out)!r}: --format c writes a directory ({HEADER_NAME}, {SOURCE_NAME}, "
            f"{SIDECAR_NAME}); name a directory, not a {out.suffix} file"
        )
    if out.exists() and not out.is_dir():
        raise ExportError(f"--out {str(out)!r}: is a file; --format c needs a directory")
    check_out_parent(out)


def c_actions(layers, norm: FoldedNormalization, obs: np.ndarray) -> np.ndarray:
    """The generated C code's computation in NumPy float32 (``(N, D)`` -> ``(N, 4)``)."""
    x = norm(obs)
    for layer in layers:
        x = apply_activation(x @ layer.weight.T + layer.bias, layer.activation, layer.alpha)
    return np.clip(x, -1.0, 1.0).astype(np.float32)


def _artifact(widths: list[int], layers) -> dict:
    """The ``artifact`` section of the C sidecar (``c_sha256`` is set once rendered)."""
    return {
        "c_header": HEADER_NAME,
        "c_source": SOURCE_NAME,
        "c_sha256": None,
        "c_function": f"void {FUNCTION_NAME}(const float *obs, float *action)",
        "input": {"name": "obs", "shape": [widths[0]], "dtype": "float32"},
        "output": {"name": "action", "shape": [widths[-1]], "dtype": "float32"},
        "network": {"layer_sizes": widths, "activations": [x.activation for x in layers]},
    }


def _verify(agent, layers, norm: FoldedNormalization, samples: int, seed: int) -> tuple[float, int]:
    """``(largest |C - SB3| action difference, observations compared)`` on a short rollout;
    ExportError above ``VERIFY_TOL`` (then nothing is written)."""
    obs = verification_observations(agent, agent.task_config, samples, seed)
    got, expected = c_actions(layers, norm, obs), sb3_actions(agent, obs)
    return matched_actions(got, expected, "the C arithmetic"), len(obs)


def export_c(
    run: str | os.PathLike,
    out_dir: str | os.PathLike,
    best: bool = False,
    verify_samples: int = 256,
    seed: int = 0,
) -> CExportResult:
    """Write ``quadgym_policy.h``, ``quadgym_policy.c`` and ``policy.json`` into ``out_dir``.

    Args:
        run: run directory, its ``best/`` or a model ``.zip``; ``config.yaml`` is required.
        out_dir: the directory (made if missing; the three files are replaced atomically).
        best: export ``best/best_model.zip``.
        verify_samples: observations (from a short rollout) on which the NumPy mirror of the
            C arithmetic must match SB3's ``predict`` to ``VERIFY_TOL``; nothing is written
            otherwise.
        seed: reset seed of that rollout.

    Raises:
        FileNotFoundError: the run has no model (message from ``resolve_run``).
        ExportError: no config.yaml, a bad ``out_dir``, an unsupported policy, a failed check.
    """
    out = Path(out_dir)
    _check_out_dir(out)
    loaded = load_policy(run, best)
    agent = loaded.agent
    layers = actor_layers(agent.model.policy)
    norm = FoldedNormalization.from_normalizer(agent.normalizer, loaded.obs_dim)
    widths = [loaded.obs_dim, *(len(layer.bias) for layer in layers)]
    n_params = sum(layer.weight.size + layer.bias.size for layer in layers)
    sidecar = build_sidecar(
        loaded.env,
        artifact=_artifact(widths, layers),
        normalizer=agent.normalizer,
        source=loaded.source,
        version=quadgym_version(),
        fmt=C_SIDECAR_FORMAT,
    )
    loaded.env.close()
    header = render_header(sidecar, widths, n_params).encode("ascii")
    source = render_source(layers, norm, sidecar).encode("ascii")
    sidecar["c_sha256"] = {
        "header": hashlib.sha256(header).hexdigest(),
        "source": hashlib.sha256(source).hexdigest(),
    }
    diff, samples = _verify(agent, layers, norm, verify_samples, seed)
    meta = (json.dumps(sidecar, indent=2) + "\n").encode("utf-8")
    paths = out / HEADER_NAME, out / SOURCE_NAME, out / SIDECAR_NAME
    write_files(list(zip(paths, (header, source, meta))))
    return CExportResult(*paths, diff, samples, n_params, sidecar)
