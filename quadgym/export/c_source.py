"""C99 source of an exported policy: ``quadgym_policy.h`` and ``quadgym_policy.c``.

The generated ``quadgym_policy_act(const float *obs, float *action)`` computes what the ONNX
graph computes (:mod:`quadgym.export.extract`), in float32 throughout:

    z = clip((obs - mean) * inv_std, -clip_obs, clip_obs)        # VecNormalize, folded
    h = act_k(W_k h + b_k) for each hidden layer; a = clip(W h + b, -1, 1)

The mean is stored as a float32 pair ``mean_hi + mean_lo`` (``mean_lo`` the rounding error
of ``mean_hi``) and subtracted in two steps, so an observation close to its mean keeps the
float64 normalization's accuracy (Dekker, "A floating-point technique for extending the
available precision", 1971); ``inv_std = 1 / sqrt(var + epsilon)`` is rounded once from float64.
:class:`FoldedNormalization` mirrors that arithmetic in NumPy for the export's verification.

The code has no heap, no libc besides ``math.h`` (``tanhf``, ``expm1f``, ``expf``, ``erff``
where the activation needs them) and two static work buffers (``.bss``): call it from one
task only. Every float literal has 9 significant digits, so it reads back as the same float32.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from typing import Any

import numpy as np

from quadgym.export.extract import Dense

HEADER_NAME = "quadgym_policy.h"
SOURCE_NAME = "quadgym_policy.c"
FUNCTION_NAME = "quadgym_policy_act"
PREFIX = "QUADGYM_POLICY"

# The C expression of each activation of ``v`` (``{alpha}``: ELU alpha, LeakyReLU slope); the
# formulas of torch.nn.Tanh, ReLU, ELU, LeakyReLU, GELU (erf form) and SiLU.
_C_ACTIVATIONS = {
    "tanh": "tanhf(v)",
    "relu": "v > 0.0f ? v : 0.0f",
    "elu": "v > 0.0f ? v : {alpha} * expm1f(v)",
    "leaky_relu": "v > 0.0f ? v : {alpha} * v",
    "gelu": "0.5f * v * (1.0f + erff(v * 7.07106781e-01f))",
    "silu": "v / (1.0f + expf(-v))",
}


@dataclass(frozen=True)
class FoldedNormalization:
    """The VecNormalize transform as the C code applies it (float32 constants)."""

    mean_hi: np.ndarray
    mean_lo: np.ndarray
    inv_std: np.ndarray
    clip: np.float32

    @classmethod
    def from_normalizer(cls, normalizer, obs_dim: int) -> FoldedNormalization:
        """Fold an :class:`~quadgym.evaluation.agents.ObsNormalizer` (None: identity)."""
        if normalizer is None:
            one, zero = np.ones(obs_dim, np.float32), np.zeros(obs_dim, np.float32)
            return cls(zero, zero, one, np.float32(np.finfo(np.float32).max))
        mean = np.asarray(normalizer.mean, np.float64)
        hi = mean.astype(np.float32)
        lo = (mean - hi.astype(np.float64)).astype(np.float32)
        inv_std = 1.0 / np.sqrt(np.asarray(normalizer.var, np.float64) + normalizer.epsilon)
        return cls(hi, lo, inv_std.astype(np.float32), np.float32(normalizer.clip_obs))

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """``clip(((obs - mean_hi) - mean_lo) * inv_std)`` in float32, as the C code does."""
        x = np.asarray(obs, dtype=np.float32)
        z = ((x - self.mean_hi) - self.mean_lo) * self.inv_std
        return np.clip(z, -self.clip, self.clip).astype(np.float32)


def c_float(value: float) -> str:
    """A C float literal that reads back as ``float32(value)`` (9 significant digits)."""
    v = np.float32(value)
    if not np.isfinite(v):
        raise ValueError(f"cannot write {value!r} as a finite C float")
    return f"{float(v):.8e}f"


def _array(name: str, values: np.ndarray, per_line: int = 6) -> str:
    """``static const float name[..] = {...};`` for a 1-D or 2-D float32 array."""
    values = np.asarray(values, dtype=np.float32)
    dims = "".join(f"[{n}]" for n in values.shape)

    def row(v: np.ndarray, indent: str) -> str:
        items = [c_float(x) for x in v]
        lines = [", ".join(items[i : i + per_line]) for i in range(0, len(items), per_line)]
        return "{\n" + ",\n".join(indent + "    " + ln for ln in lines) + f"\n{indent}}}"

    if values.ndim == 1:
        body = row(values, "")
    else:
        body = "{\n" + ",\n".join("    " + row(r, "    ") for r in values) + "\n}"
    return f"static const float {name}{dims} = {body};\n"


def comment_text(text: str) -> str:
    """``text`` safe inside a C block comment (ASCII, no comment terminator)."""
    text = text.encode("ascii", "backslashreplace").decode("ascii")
    return text.replace("*/", "* /").replace("/*", "/ *")


def macro_names(names: list[str]) -> list[str]:
    """Unique ``QUADGYM_POLICY_OBS_<NAME>`` macro names for the observation entries."""
    out: list[str] = []
    for i, name in enumerate(names):
        macro = f"{PREFIX}_OBS_" + (re.sub(r"[^0-9A-Za-z]+", "_", name).strip("_").upper() or "X")
        out.append(f"{macro}_{i}" if macro in out else macro)
    return out


def render_header(sidecar: dict[str, Any], widths: list[int], n_params: int) -> str:
    """``quadgym_policy.h``: sizes, rate, observation indices, the action contract."""
    names = sidecar["observation"]["names"]
    obs_lines = "\n".join(
        f"#define {m} {i} /* {comment_text(n)} */"
        for i, (m, n) in enumerate(zip(macro_names(names), names))
    )
    action = "\n".join(
        f" *       {comment_text(k)}: {comment_text(json.dumps(v))}"
        for k, v in sorted(sidecar["action"].items())
    )
    src = sidecar["source"]
    return f"""/* {HEADER_NAME}: a quadgym policy exported by quadgym-export --format c.
 *
 * Generated by quadgym {comment_text(sidecar["quadgym_version"])} from
 * {comment_text(src["model"])} ({src["num_timesteps"]} timesteps).
 * MLP {" x ".join(map(str, widths))}, {n_params} float32 parameters; policy.json (the sidecar)
 * describes the same policy. Contract (docs/deploy.md, "Calling the C policy"):
 *   - call {FUNCTION_NAME}(obs, action) at {PREFIX}_CONTROL_HZ, from one task only
 *     (it uses static work buffers);
 *   - obs: {PREFIX}_OBS_DIM raw (unnormalized) floats in the order of the
 *     {PREFIX}_OBS_* indices below, SI units, NED world frame, FRD body frame;
 *     the normalization is inside; a NaN or inf in obs gives NaN actions: check first;
 *   - action: {PREFIX}_ACTION_DIM floats in [-1, 1] (clipped inside), mode
 *     {PREFIX}_ACTION_MODE, mapped to the vehicle as in the sidecar's "action" section:
{action}
 */
#ifndef QUADGYM_POLICY_H
#define QUADGYM_POLICY_H

#define {PREFIX}_OBS_DIM {len(names)}
#define {PREFIX}_ACTION_DIM {widths[-1]}
#define {PREFIX}_CONTROL_HZ {c_float(sidecar["control_hz"])}
#define {PREFIX}_DT_S {c_float(sidecar["dt_s"])}
#define {PREFIX}_ACTION_MODE "{comment_text(sidecar["action"]["mode"])}"

/* Observation indices (obs[{PREFIX}_OBS_...]). */
{obs_lines}

#ifdef __cplusplus
extern "C" {{
#endif

/* Deterministic action of one raw observation:
 * obs[{PREFIX}_OBS_DIM] -> action[{PREFIX}_ACTION_DIM]. */
void {FUNCTION_NAME}(const float *obs, float *action);

#ifdef __cplusplus
}}
#endif

#endif /* QUADGYM_POLICY_H */
"""


def _layer_code(k: int, layer: Dense, src: str, dst: str) -> str:
    """The statements of layer ``k``: ``dst = act(W src + b)`` (the last layer clips)."""
    n_out, n_in = layer.weight.shape
    call = f"    quadgym_dense(&quadgym_w{k}[0][0], quadgym_b{k}, {n_out}, {n_in}, {src}, {dst});\n"
    if layer.activation == "identity":
        return call
    expr = _C_ACTIVATIONS[layer.activation].format(alpha=c_float(layer.alpha))
    return (
        call
        + f"    for (i = 0; i < {n_out}; ++i) {{\n"
        + f"        const float v = {dst}[i];\n"
        + f"        {dst}[i] = {expr};\n"
        + "    }\n"
    )


# The one matrix-vector product of every layer (a fixed part of quadgym_policy.c).
_DENSE_C = """\
/* y[n_out] = W[n_out][n_in] x[n_in] + b[n_out] (torch.nn.Linear, row-major W); four
 * partial sums, so the additions do not wait on each other. */
static void quadgym_dense(const float *w, const float *b, int n_out, int n_in,
                          const float *x, float *y)
{
    int j, i;
    for (j = 0; j < n_out; ++j) {
        const float *row = w + j * n_in;
        float s0 = 0.0f, s1 = 0.0f, s2 = 0.0f, s3 = 0.0f;
        for (i = 0; i + 3 < n_in; i += 4) {
            s0 += row[i] * x[i];
            s1 += row[i + 1] * x[i + 1];
            s2 += row[i + 2] * x[i + 2];
            s3 += row[i + 3] * x[i + 3];
        }
        for (; i < n_in; ++i) {
            s0 += row[i] * x[i];
        }
        y[j] = b[j] + ((s0 + s1) + (s2 + s3));
    }
}
"""


def render_source(layers: list[Dense], norm: FoldedNormalization, sidecar: dict[str, Any]) -> str:
    """``quadgym_policy.c``: the constants and ``quadgym_policy_act``."""
    obs_dim = len(norm.mean_hi)
    width = max([obs_dim, *(len(layer.bias) for layer in layers)])
    arrays = [
        _array("quadgym_obs_mean_hi", norm.mean_hi),
        _array("quadgym_obs_mean_lo", norm.mean_lo),
        _array("quadgym_obs_inv_std", norm.inv_std),
    ]
    body, buf = [], ["quadgym_buf_a", "quadgym_buf_b"]
    for k, layer in enumerate(layers):
        arrays.append(_array(f"quadgym_w{k}", layer.weight))
        arrays.append(_array(f"quadgym_b{k}", layer.bias))
        body.append(_layer_code(k, layer, buf[k % 2], buf[(k + 1) % 2]))
    out = buf[len(layers) % 2]
    acts = sorted({layer.activation for layer in layers} - {"identity"})
    return f"""/* {SOURCE_NAME}: generated by quadgym-export --format c (see {HEADER_NAME}).
 * Activations: {", ".join(acts) or "none"}; clip_obs {c_float(norm.clip)}.
 * Do not edit: re-export the run instead.
 */
#include "{HEADER_NAME}"

#include <math.h>

#define QUADGYM_WIDTH {width}
#define QUADGYM_CLIP_OBS {c_float(norm.clip)}

{"".join(a + chr(10) for a in arrays)}static float quadgym_buf_a[QUADGYM_WIDTH];
static float quadgym_buf_b[QUADGYM_WIDTH];

{_DENSE_C}
void {FUNCTION_NAME}(const float *obs, float *action)
{{
    int i;
    for (i = 0; i < {PREFIX}_OBS_DIM; ++i) {{
        float z = ((obs[i] - quadgym_obs_mean_hi[i]) - quadgym_obs_mean_lo[i])
                  * quadgym_obs_inv_std[i];
        z = z < -QUADGYM_CLIP_OBS ? -QUADGYM_CLIP_OBS : z;
        quadgym_buf_a[i] = z > QUADGYM_CLIP_OBS ? QUADGYM_CLIP_OBS : z;
    }}
{"".join(body)}    for (i = 0; i < {PREFIX}_ACTION_DIM; ++i) {{
        const float a = {out}[i];
        action[i] = a < -1.0f ? -1.0f : (a > 1.0f ? 1.0f : a);
    }}
}}
"""
