"""Learnability of quadgym/Hover-v0 in the ctbr action mode: PPO with ``hover_ctbr_ppo.yaml``.

The hover benchmark (``bench_train_hover.py``: same success definition, evaluation and
targets, >= 95 % success with a median final error <= 2 cm) with the policy commanding
collective thrust and body rates through the vehicle's 200 Hz rate loop (docs/ctbr.md).
``--plot FILE`` also draws success rate and median final error against wall time.

    python benchmarks/bench_train_ctbr.py --json ctbr.json --plot docs/figures/ctbr_learning.png
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_train_hover

from quadgym.files import atomic_write_bytes


def plot_curves(curves: dict[str, list[dict]], path: str, title: str) -> None:
    """Success rate and median final error (log scale) against wall time, one line per
    labelled curve, as a PNG (written atomically)."""
    import io

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(6, 5))
    for label, curve in curves.items():
        t = [r["wall_time_s"] for r in curve]
        ax1.plot(t, [100 * r["success_rate"] for r in curve], "o-", label=label)
        ax2.semilogy(t, [100 * r["final_error_median_m"] for r in curve], "o-", label=label)
    ax1.axhline(100 * bench_train_hover.TARGET_SUCCESS, ls="--", c="gray")
    ax1.set_ylabel("success (%)")
    ax1.set_title(title)
    ax1.legend()
    ax2.axhline(100 * bench_train_hover.TARGET_MEDIAN_M, ls="--", c="gray")
    ax2.set_ylabel("median final error (cm)")
    ax2.set_xlabel("wall time (s), set-up and evaluations included")
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    plt.close(fig)
    atomic_write_bytes(path, buf.getvalue())


def main(argv=None) -> int:
    """The hover benchmark's command line with the ctbr config, plus ``--plot``."""
    argv = list(sys.argv[1:] if argv is None else argv)
    plot = None
    if "--plot" in argv:
        i = argv.index("--plot")
        plot = argv[i + 1]
        del argv[i : i + 2]
        if "--json" not in argv:
            argv += ["--json", str(Path(plot).with_suffix(".json"))]
    code = bench_train_hover.main(
        argv, config="hover_ctbr_ppo", description=__doc__.splitlines()[0]
    )
    if plot is not None:
        out = json.loads(Path(argv[argv.index("--json") + 1]).read_text())
        plot_curves({"ctbr": out["curve"]}, plot, "PPO hover, ctbr action mode")
    return code


if __name__ == "__main__":
    sys.exit(main())
