"""Fly an exported policy in the simulator with onnxruntime only (no torch, no SB3).

    quadgym-export runs/<run> --out policy.onnx
    python examples/fly_onnx.py policy.onnx --episodes 20 [--seed 0] [--set episode_s=5]

The loop below is what a flight computer does every ``1 / control_hz`` seconds: read the raw
observation (layout in the sidecar), call the graph, send the action. The env is rebuilt from
the sidecar's ``env_config``; ``--set KEY=VALUE`` changes it (e.g. ``wind.enabled=true``).
``--save FILE.npz`` stores actions, episode lengths and outcomes.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass

import numpy as np

from quadgym.cli.common import UsageError, run_main
from quadgym.config import deep_merge, parse_overrides
from quadgym.envs import QuadVectorEnv, load_task_config
from quadgym.export import OnnxPolicy
from quadgym.files import atomic_write_bytes
from quadgym.options import OptionParser, option, set_option


def fly(policy: OnnxPolicy, config, episodes: int, seed: int) -> dict[str, np.ndarray]:
    """One episode in each of ``episodes`` envs; ended envs are parked with zero actions."""
    env = QuadVectorEnv(
        num_envs=episodes, config=config, autoreset_mode="disabled", vehicle=policy.vehicle
    )
    policy.check(env)
    obs, _ = env.reset(seed=seed)
    done = np.zeros(episodes, dtype=bool)
    length = np.full(episodes, env.max_steps)
    success = np.zeros(episodes, dtype=bool)
    reason = np.full(episodes, "", dtype=object)
    actions = []
    for t in range(env.max_steps):
        a = policy.act(obs)  # (N, 4) in [-1, 1], normalization and clipping inside the graph
        a[done] = 0.0
        actions.append(a)
        obs, _, term, trunc, info = env.step(a)
        ended = (term | trunc) & ~done
        if ended.any():
            length[ended] = t + 1
            success[ended] = info["is_success"][ended]
            reason[ended] = info["reason"][ended]
            done |= ended
        if done.all():
            break
    env.close()
    return {
        "actions": np.stack(actions),
        "length": length,
        "success": success,
        "reason": reason.astype(str),
    }


@dataclass(frozen=True)
class Args:
    """The options of this example (declared once, as the quadgym commands do)."""

    policy: str | None = option(
        None, positional=True, help="the exported .onnx file (its .json sidecar next to it)"
    )
    episodes: int = option(20, ge=1, help="episodes, all flown at once (default 20)")
    seed: int = option(0, ge=0, help="reset seed")
    overrides: tuple[str, ...] = set_option("wind.enabled=true episode_s=5")
    save: str | None = option(None, metavar="FILE.npz", help="store actions and outcomes")


def run(args: Args) -> int:
    """Fly ``args.policy``; bad input raises UsageError/ConfigError (one line, exit 2)."""
    if args.policy is None:
        raise UsageError("policy", "required: the exported .onnx file")
    try:
        policy = OnnxPolicy(args.policy)
    except (FileNotFoundError, ValueError) as exc:
        raise UsageError("policy", str(exc)) from None
    config = load_task_config(config=deep_merge(policy.env_config, parse_overrides(args.overrides)))
    result = fly(policy, config, args.episodes, args.seed)
    reasons, counts = np.unique(result["reason"], return_counts=True)
    print(
        f"{policy.name}: {args.episodes} episodes at {policy.control_hz:g} Hz, success "
        f"{result['success'].mean():.0%}; ends: {dict(zip(reasons.tolist(), counts.tolist()))}"
    )
    if args.save:
        import io

        buf = io.BytesIO()
        np.savez(buf, **result)
        atomic_write_bytes(args.save, buf.getvalue())
    return 0


def main(argv=None) -> int:
    """Run the example; 0 ok, 2 a user mistake (one line)."""
    parser = OptionParser(Args, prog="fly_onnx.py", description=__doc__.split("\n")[0])
    return run_main("fly_onnx.py", parser, argv, run)


if __name__ == "__main__":
    sys.exit(main())
