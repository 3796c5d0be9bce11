"""``quadgym-train``: PPO on a quadgym task from a train config (``configs/hover_ppo.yaml``).

Examples::

    quadgym-train                                     # hover, configs/hover_ppo.yaml
    quadgym-train --config waypoint_ppo --seed 3
    quadgym-train --set ppo.n_steps=64 --set train.num_envs=32 --total-timesteps 200000
    quadgym-train --resume runs/hover__ppo__0__20250101-120000 --total-timesteps 4000000

The run directory layout is described in :mod:`quadgym.training`.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from quadgym.config import ConfigError, deep_merge, parse_overrides


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``quadgym-train``."""
    p = argparse.ArgumentParser(
        prog="quadgym-train",
        description="Train PPO (Stable-Baselines3) on a quadgym task.",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    p.add_argument(
        "--config",
        default="hover_ppo",
        help="train config: a YAML path or a packaged name (hover_ppo, waypoint_ppo)",
    )
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a config value by dotted key, e.g. ppo.n_steps=64 or "
        "env.reward.position=2.0 (repeatable; values are YAML)",
    )
    p.add_argument("--seed", type=int, default=None, help="train.seed")
    p.add_argument(
        "--total-timesteps",
        type=int,
        default=None,
        help="train.total_timesteps (with --resume: the new total, counting the "
        "steps already trained)",
    )
    p.add_argument(
        "--run-dir",
        default=None,
        help="run directory (default: <train.run_root>/<task>__ppo__<seed>__<stamp>)",
    )
    p.add_argument(
        "--resume",
        default=None,
        metavar="RUN_DIR",
        help="continue RUN_DIR from its newest checkpoint or model.zip with its "
        "normalization stats; only train.* settings may be changed",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--quiet", action="store_true", help="print nothing but errors")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``quadgym-train``; returns the exit code (2 on a config error, 130 if interrupted)."""
    args = build_parser().parse_args(argv)
    from quadgym import training

    try:
        overrides = parse_overrides(args.overrides)
        extra: dict = {}
        if args.seed is not None:
            extra["seed"] = args.seed
        if args.total_timesteps is not None:
            extra["total_timesteps"] = args.total_timesteps
        if extra:
            overrides = deep_merge(overrides, {"train": extra})
        if args.resume is not None:
            if args.run_dir is not None:
                raise ConfigError("--run-dir and --resume exclude each other")
            cfg = training.resume_config(args.resume, overrides)
        else:
            cfg = training.load_train_config(args.config, overrides)
    except ConfigError as exc:
        print(f"quadgym-train: config error: {exc}", file=sys.stderr)
        return 2

    log = (lambda *a, **k: None) if args.quiet else print
    try:
        result = training.train(
            cfg,
            run_dir=args.resume if args.resume is not None else args.run_dir,
            resume=args.resume is not None,
            progress_bar=False if args.no_progress or args.quiet else None,
            log=log,
        )
    except (FileNotFoundError, FileExistsError) as exc:
        print(f"quadgym-train: {exc}", file=sys.stderr)
        return 2
    return 130 if result.summary["interrupted"] else 0


if __name__ == "__main__":
    sys.exit(main())
