"""Fleet figures: env throughput in drone-steps/s, and PPO against the ORCA baseline on swap.

1. Throughput (``throughput``): ``QuadVectorEnv`` of N = 512 env groups x K = 8 drones
   (4096 rows) on ``swap`` with collisions (swept over every substep) and downwash on, hover
   actions, autoreset on; next to it, in the same run, the single-drone ``hover`` env at
   N = 4096. Best and median of several timed batches (the machine is shared).
   ``--baseline DIR`` also times the quadgym checkout in DIR (``git worktree add /tmp/old
   <commit>``) in subprocesses, A B B A with this one, and prints new/old.
2. Comparison (``compare --policy RUN_DIR``): a trained policy (``python -m quadgym train
   --config configs/swap_ppo.yaml``) and the baselines ``pid-orca`` / ``pid-line`` on the same
   ``--episodes`` unseen-seed swap episodes (seed 12345: training and its evaluations use
   seeds 0 and 1000), K from the run's config.

Run:  python benchmarks/bench_fleet.py throughput [--steps 50] [--baseline DIR]
      python benchmarks/bench_fleet.py compare --policy runs/swap... [--episodes 200]

Both print the reference workload's time (/work/shared/bench/reference_workload.py) when it
exists: the issue's targets are for a machine where it prints 0.9 s. Targets: >= 0.5 M
drone-steps/s at 512 x 8; PPO >= 95 % success and 0 collisions in 200 episodes (K = 4).
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
from reference import reference_figure  # benchmarks/reference.py (run as a script)

FLEET = "swap 512 x 8 (downwash, contacts)"


def steps_per_second(env, steps: int, repeats: int) -> tuple[float, float]:
    """Best and median rows x steps per second of ``steps`` hover steps, ``repeats`` times."""
    env.reset(seed=0)
    cmd = np.full((env.num_envs, 4), env.params.omega_hover_cmd_rad_s)
    action = env.rotor_command_to_action(cmd)
    env.step(action)  # warm up
    rates = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(steps):
            env.step(action)
        rates.append(env.num_envs * steps / (time.perf_counter() - t0))
    return max(rates), statistics.median(rates)


def measure_throughput(steps: int, repeats: int) -> dict[str, list[float]]:
    """Label -> [best, median] drone-steps/s of the fleet and the hover env, one after the
    other in this process."""
    from quadgym.envs import QuadVectorEnv

    fleet = QuadVectorEnv(
        num_envs=512 * 8, task="swap", fleet={"num_drones": 8}, downwash={"enabled": True}
    )
    hover = QuadVectorEnv(num_envs=4096, task="hover")
    return {
        name: list(steps_per_second(env, steps, repeats))
        for name, env in ((FLEET, fleet), ("hover 4096", hover))
    }


def throughput(args) -> None:
    rounds = [measure_throughput(args.steps, args.repeats)]
    old = []
    if args.baseline:  # A B B A: a drifting load hits both checkouts alike
        from bench_envs import measure_in_checkout

        call = ("bench_fleet", "measure_throughput", args.steps, args.repeats)
        old = [measure_in_checkout(args.baseline, *call) for _ in range(2)]
        rounds.append(measure_throughput(args.steps, args.repeats))
    for title, runs in (("this checkout", rounds), (f"baseline {args.baseline}", old)):
        if not runs:
            continue
        print(title)
        for name in runs[0]:
            best = max(r[name][0] for r in runs)
            median = statistics.median(r[name][1] for r in runs)
            print(f"  {name}: {best / 1e6:.3f} M drone-steps/s best, {median / 1e6:.3f} M median")
    if old:
        for name in rounds[0]:
            ratio = max(r[name][0] for r in rounds) / max(r[name][0] for r in old)
            print(f"{name}: new/baseline {ratio:.2f}x (best against best)")
    print(f"reference workload: {reference_figure()}")


def compare(args) -> None:
    from quadgym.dynamics import QuadrotorParams
    from quadgym.evaluation.agents import PPOAgent
    from quadgym.evaluation.baselines import make_controller_agents
    from quadgym.evaluation.metrics import evaluate_trajectories
    from quadgym.evaluation.results import format_table
    from quadgym.evaluation.rollout import compare as run_compare

    policy = PPOAgent.from_run(args.policy, best=args.best)
    cfg = policy.task_config
    design = QuadrotorParams.from_yaml(cfg.vehicle)
    agents = [policy, *make_controller_agents(["pid-orca", "pid-line"], design, dt=cfg.dt)]
    t0 = time.perf_counter()
    trajs = run_compare(agents, cfg, args.episodes, args.seed)
    rows = [evaluate_trajectories(t)[0] for t in trajs]
    print(
        f"swap K = {cfg.fleet.num_drones}: {args.episodes} episodes, seed {args.seed}, "
        f"{time.perf_counter() - t0:.0f} s"
    )
    print(format_table(rows))
    for r in rows:
        pairs = r.get("collision_pairs", [])
        print(f"{r['agent']}: collisions in {len(pairs)} episodes {pairs[:8]}")
    print(f"reference workload: {reference_figure()}")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="what", required=True)
    t = sub.add_parser("throughput")
    t.add_argument("--steps", type=int, default=50)
    t.add_argument("--repeats", type=int, default=3)
    t.add_argument("--baseline", metavar="DIR", help="also time the quadgym checkout in DIR")
    c = sub.add_parser("compare")
    c.add_argument("--policy", required=True)
    c.add_argument("--best", action="store_true", help="the run's best/ model")
    c.add_argument("--episodes", type=int, default=200)
    c.add_argument("--seed", type=int, default=12345)
    args = p.parse_args()
    if args.what == "throughput":
        throughput(args)
    else:
        compare(args)


if __name__ == "__main__":
    main()
