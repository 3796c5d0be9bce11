"""``quadgym-sweep``: seeds, grids and hyperparameter searches of quadgym-train runs on Ray Tune.

Examples::

    quadgym-sweep hover_seeds                       # configs/sweeps/hover_seeds.yaml, local Ray
    quadgym-sweep my_sweep.yaml --set seeds=3 --set train.total_timesteps=1e6
    quadgym-sweep hover_search --address auto       # on a running Ray cluster
    quadgym-sweep --resume sweeps/hover_seeds__20250101-120000

The sweep file is described in :mod:`quadgym.sweeps.spec` and docs/sweeps.md.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from dataclasses import dataclass

from quadgym.cli.common import UsageError, run_main
from quadgym.config import check_writable
from quadgym.options import OptionParser, option, set_option

PROG = "quadgym-sweep"


EPILOG = """outputs (in <storage>/<name>__<stamp>/): trials/<trial>/ (run directories),
  results.json, results.csv (per grid point: mean, median, IQM, 95% CI),
  trials.csv, learning_curves.png, best_config.yaml (search), tune/ (Ray Tune).
exit codes: 0 ok, 1 a trial failed, 2 bad input (nothing started), 130 interrupted
  (resume with --resume <sweep dir>)."""


@dataclass(frozen=True)
class SweepArgs:
    """The options of ``quadgym-sweep`` (each declared once, here)."""

    sweep: str | None = option(
        None,
        positional=True,
        help="sweep file: a YAML path or a packaged name, e.g. hover_seeds (any file of "
        "quadgym/configs/sweeps/ by its stem)",
    )
    address: str | None = option(
        None,
        help="Ray cluster to use: 'auto' (the local node's cluster) or HOST:PORT of the head "
        "(default: an embedded local Ray with all cores)",
    )
    storage: str = option(
        "sweeps", help="directory for sweep directories; on a cluster a path every node sees"
    )
    resume: str | None = option(
        None,
        metavar="SWEEP_DIR",
        help="continue an interrupted sweep: finished trials are kept, the others resume "
        "from their newest checkpoints",
    )
    overrides: tuple[str, ...] = set_option("train.total_timesteps=1e6 or seeds=3")
    quiet: bool = option(False, help="print only the results table")


def build_parser() -> OptionParser:
    """The argument parser of ``quadgym-sweep``: the fields of :class:`SweepArgs`."""
    return OptionParser(
        SweepArgs,
        prog=PROG,
        description="Run a sweep (seeds x grid, or an Optuna search with ASHA) of quadgym-train "
        "runs on Ray Tune; every trial is a normal run directory.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=EPILOG,
    )


def _run(args: SweepArgs) -> int:
    from quadgym.sweeps import results, runner
    from quadgym.sweeps.spec import load_sweep

    if args.resume is not None:
        if args.sweep is not None or args.overrides:
            raise UsageError(
                "--resume", "takes no sweep file and no --set (a sweep resumes as it was started)"
            )
        spec = runner.load_sweep_dir(args.resume)
    elif args.sweep is None:
        raise UsageError("sweep", "give a sweep file (or --resume SWEEP_DIR)")
    else:
        spec = load_sweep(args.sweep, args.overrides)  # every trial's config checked here
    if args.resume is None:
        check_writable(args.storage, "--storage")  # a user mistake, before Ray starts
    try:
        runner.require_ray(embedded=args.address is None)
    except ImportError as exc:
        raise UsageError("ray", str(exc)) from None
    from quadgym.sweeps.api import run_sweep

    log = (lambda *a, **k: None) if args.quiet else print
    out = run_sweep(
        spec, storage=args.storage, address=args.address, resume_dir=args.resume, log=log
    )
    if spec.search is None:
        print(results.format_table(out.points))
    else:
        print(results.format_search_table(out.records, spec.search.metric, spec.search.mode))
    if out.best is not None:
        print(
            f"best trial: {out.best['trial']} ({out.best['metric']} = {out.best['value']}); "
            f"config: {out.sweep_dir / 'best_config.yaml'}"
        )
    print(f"results: {out.sweep_dir / 'results.json'}")
    if out.interrupted:
        print(
            f"{PROG}: interrupted; continue with: {PROG} --resume {out.sweep_dir}", file=sys.stderr
        )
        return 130
    failed = [r["trial"] for r in out.records if r["status"] == "error"]
    if failed:
        print(f"{PROG}: {len(failed)} trial(s) failed: {', '.join(failed)}", file=sys.stderr)
        return 1
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``quadgym-sweep``; returns the exit code."""
    return run_main(PROG, build_parser(), argv, _run)


if __name__ == "__main__":
    sys.exit(main())
