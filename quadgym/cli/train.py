"""``quadgym-train``: PPO on a quadgym task from a train config (``configs/hover_ppo.yaml``).

Examples::

    quadgym-train                                     # hover, configs/hover_ppo.yaml
    quadgym-train --config waypoint_ppo --seed 3
    quadgym-train --set ppo.n_steps=64 train.num_envs=32 --total-timesteps 2e5
    quadgym-train --resume runs/hover__ppo__0__20250101-120000 --total-timesteps 4e6

Exit codes: 0 done, 2 a user mistake (one line, nothing created), 130 stopped by SIGINT
(Ctrl-C), 143 stopped by SIGTERM (the model is saved either way; continue with ``--resume``).
The run directory is described in ``docs/runs.md``.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from dataclasses import dataclass

from quadgym.cli.common import UsageError, run_main
from quadgym.options import OptionParser, config_option, option, set_option

PROG = "quadgym-train"


@dataclass(frozen=True)
class TrainArgs:
    """The options of ``quadgym-train`` (each declared once, here)."""

    config: str | None = config_option(
        "train config: a YAML path (must exist) or a packaged name: the stem of any "
        "quadgym/configs/*_ppo.yaml, e.g. hover_crazyflie_ppo; default hover_ppo. "
        "Not allowed with --resume"
    )
    overrides: tuple[str, ...] = set_option("ppo.n_steps=64 env.reward.position=2.0")
    seed: int | None = option(None, ge=0, help="train.seed")
    total_timesteps: int | None = option(
        None,
        ge=1,
        help="train.total_timesteps, e.g. 2e6 or 2_000_000 (with --resume: the new total, "
        "counting the steps already trained)",
    )
    run_dir: str | None = option(
        None, help="run directory (default: <train.run_root>/<task>__ppo__<seed>__<stamp>)"
    )
    resume: str | None = option(
        None,
        metavar="RUN_DIR",
        help="continue RUN_DIR from its newest intact model with its normalization stats; "
        "only the settings a resume applies may be changed (docs/runs.md)",
    )
    allow_missing_vecnormalize: bool = option(
        False,
        help="with --resume: start new normalization statistics if vecnormalize.pkl is gone",
    )
    no_progress: bool = option(False, help="no progress bar")
    quiet: bool = option(False, help="print nothing but errors")


def build_parser() -> OptionParser:
    """The argument parser of ``quadgym-train``: the fields of :class:`TrainArgs`."""
    return OptionParser(
        TrainArgs, prog=PROG, description="Train PPO (Stable-Baselines3) on a quadgym task."
    )


def _config(args: TrainArgs):
    """The validated TrainConfig of the command line (nothing is written)."""
    from quadgym import training
    from quadgym.config import deep_merge, parse_overrides

    overrides = parse_overrides(args.overrides)
    extra: dict = {}
    if args.seed is not None:
        extra["seed"] = args.seed
    if args.total_timesteps is not None:
        extra["total_timesteps"] = args.total_timesteps
    if extra:
        overrides = deep_merge(overrides, {"train": extra})
    if args.resume is None:
        return training.load_train_config(args.config, overrides)
    if args.run_dir is not None:
        raise UsageError("--run-dir", "--run-dir and --resume exclude each other")
    if args.config is not None:
        raise UsageError(
            "--config", "a resumed run keeps its own config.yaml; drop --config with --resume"
        )
    return training.resume_config(args.resume, overrides)


def run(args: TrainArgs) -> int:
    """Validate the config, train, and return the exit code."""
    from quadgym import training

    if args.allow_missing_vecnormalize and args.resume is None:
        raise UsageError("--allow-missing-vecnormalize", "only applies with --resume")
    cfg = _config(args)
    log = (lambda *a, **k: None) if args.quiet else print
    try:
        result = training.train(
            cfg,
            run_dir=args.resume if args.resume is not None else args.run_dir,
            resume=args.resume is not None,
            progress_bar=False if args.no_progress or args.quiet else None,
            log=log,
            allow_missing_vecnormalize=args.allow_missing_vecnormalize,
        )
    except training.RunDirError as exc:
        raise UsageError("--resume" if args.resume else "--run-dir", str(exc)) from None
    return training.exit_code(result)


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``quadgym-train``; 0 done, 2 a user mistake, 130/143 stopped by SIGINT/SIGTERM."""
    return run_main(PROG, build_parser(), argv, run)


if __name__ == "__main__":
    sys.exit(main())
