"""Rollouts collected in a second process while the previous one trains
(``train.async_collection``): the envs step on one core while PPO's updates run on another.

PPO alternates two phases of about equal cost on a small network: collecting a rollout
(envs, policy forward passes) and the gradient updates on it. :class:`AsyncPPO` overlaps
them. A :class:`Collector` process holds the training envs, their ``VecNormalize``
statistics and a copy of the policy; when the main process receives rollout k it sends the
weights it has then, and the collector gathers rollout k + 1 with them while the main
process trains on rollout k. So each rollout is collected by the policy one update behind
the one that trains on it. PPO's importance ratio and clipping take the behaviour policy's
log-probabilities as stored with the rollout, so the update stays the clipped surrogate of
the policy that acted. The first rollout is collected by the initial policy, bit for bit
what SB3's in-process collection gives (``tests/test_train.py``).

The main process keeps its own training env for the spaces and for the statistics that
evaluation and saving read: after every rollout its ``VecNormalize`` takes the collector's.
Callbacks see the rollout's steps one by one as SB3 gives them (``num_timesteps`` up by the
envs each), after the rollout has arrived.
"""

from __future__ import annotations

import multiprocessing as mp
import signal
import sys
import threading
from typing import Any

import numpy as np
from stable_baselines3 import PPO

BUFFER_FIELDS = (
    "observations",
    "actions",
    "rewards",
    "returns",
    "episode_starts",
    "values",
    "log_probs",
    "advantages",
)


def _stats(vecnorm) -> dict[str, Any]:
    """The running statistics of a ``VecNormalize`` (empty without one)."""
    if vecnorm is None:
        return {}
    return {"obs_rms": vecnorm.obs_rms, "ret_rms": vecnorm.ret_rms}


def _set_stats(vecnorm, stats: dict[str, Any]) -> None:
    if vecnorm is not None and stats:
        vecnorm.obs_rms, vecnorm.ret_rms = stats["obs_rms"], stats["ret_rms"]


def _collector(cfg, conn, main_end) -> None:
    """The collector process: the training envs and a PPO of the same config; each request
    (policy weights, statistics or None) is answered with one rollout. It ends when the main
    process asks or is gone (its end of the pipe closed: a SIGKILL)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the main process stops and saves
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    main_end.close()  # a forked child holds it too: the pipe must close when the main ends
    try:
        _serve(cfg, conn)
    except (EOFError, BrokenPipeError, ConnectionResetError):
        pass


def _serve(cfg, conn) -> None:
    """:func:`_collector`'s loop."""
    import torch
    from stable_baselines3.common.callbacks import CallbackList
    from stable_baselines3.common.logger import Logger

    from quadgym.training.loop import make_vec_env

    torch.set_num_threads(1)
    t = cfg.train
    env = make_vec_env(cfg, t.num_envs, t.seed)
    model = PPO(env=env, seed=t.seed, device=t.device, verbose=0, **cfg.ppo.to_sb3())
    model.set_logger(Logger(folder=None, output_formats=[]))  # SB3's own: a $TMPDIR folder
    callback = CallbackList([])
    model._setup_learn(1, callback)  # resets the envs: the first observations
    callback.init_callback(model)
    vecnorm = model.get_vec_normalize_env()
    while True:
        msg = conn.recv()
        if msg is None:
            break
        weights, stats, skip = msg
        model.policy.load_state_dict({k: torch.from_numpy(v) for k, v in weights.items()})
        if skip:  # a resume: fresh episodes on the seed of the loaded step count
            env.seed(t.seed + skip)
            model._last_obs = env.reset()
            model._last_episode_starts = np.ones((env.num_envs,), dtype=bool)
        if stats and vecnorm is not None:  # the run's statistics (a warm start's, a resume's)
            _set_stats(vecnorm, stats)  # they hold the main process's reset of the same envs
            model._last_obs = vecnorm.normalize_obs(vecnorm.get_original_obs())
        model.ep_info_buffer.clear()
        model.collect_rollouts(env, callback, model.rollout_buffer, model.n_steps)
        buf = model.rollout_buffer
        conn.send(
            (
                {k: getattr(buf, k) for k in BUFFER_FIELDS},
                _stats(vecnorm),
                list(model.ep_info_buffer),
            )
        )
    env.close()


class Collector:
    """The collector process of a run (module docstring); started before the model exists,
    so its imports and envs overlap the main process's set-up."""

    def __init__(self, cfg) -> None:
        # Forked on Linux from a single-threaded process: no second interpreter to start and
        # import (the set-up has built no env yet, and torch runs on one thread). Spawned
        # elsewhere, and from a process with threads (a Ray worker), which a fork could leave
        # holding a lock another thread had; a spawned child imports the caller's __main__,
        # so a script that trains this way needs the `if __name__ == "__main__":` guard.
        fork = sys.platform.startswith("linux") and threading.active_count() == 1
        ctx = mp.get_context("fork" if fork else "spawn")
        self._conn, child = ctx.Pipe()
        self._process = ctx.Process(target=_collector, args=(cfg, child, self._conn), daemon=True)
        self._process.start()
        child.close()
        self._pending, self._first = False, True

    def request(self, model) -> None:
        """Ask for the next rollout with ``model``'s policy and statistics of now (the first
        request also hands over the statistics and, on a resume, the step count to reseed
        the envs with)."""
        # as NumPy arrays: torch tensors would travel as shared memory and passed descriptors
        # (a socket in $TMPDIR), arrays are plain bytes
        weights = {k: v.detach().cpu().numpy().copy() for k, v in model.policy.state_dict().items()}
        stats = _stats(model.get_vec_normalize_env()) if self._first else {}
        skip = model.num_timesteps if self._first else 0
        self._conn.send((weights, stats, skip))
        self._pending, self._first = True, False

    def receive(self, model):
        """The rollout asked for (requested now if it was not)."""
        if not self._pending:
            self.request(model)
        try:
            out = self._conn.recv()
        except EOFError:
            code = self._process.exitcode
            raise RuntimeError(f"the rollout collector process ended (exit code {code})") from None
        self._pending = False
        return out

    def close(self) -> None:
        """End the process (a rollout in flight is received and dropped first)."""
        if self._process is None:
            return
        try:
            if self._pending and self._process.is_alive():
                self._conn.recv()
            self._conn.send(None)
        except (EOFError, BrokenPipeError, OSError):
            pass
        self._process.join(timeout=10)
        if self._process.is_alive():
            self._process.kill()
            self._process.join()
        self._conn.close()
        self._process = None


class AsyncPPO(PPO):
    """SB3's PPO taking its rollouts from ``collector`` (a :class:`Collector`); without one
    it collects in process as PPO does."""

    collector: Collector | None = None

    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), "collector"]

    def collect_rollouts(self, env, callback, rollout_buffer, n_rollout_steps: int) -> bool:
        if self.collector is None:
            return super().collect_rollouts(env, callback, rollout_buffer, n_rollout_steps)
        arrays, stats, episodes = self.collector.receive(self)
        self.collector.request(self)  # the next rollout is collected while this one trains
        rollout_buffer.reset()
        for key, value in arrays.items():
            getattr(rollout_buffer, key)[...] = value
        rollout_buffer.full, rollout_buffer.pos = True, rollout_buffer.buffer_size
        _set_stats(self.get_vec_normalize_env(), stats)
        self.ep_info_buffer.extend(episodes)
        callback.on_rollout_start()
        for _ in range(n_rollout_steps):
            self.num_timesteps += env.num_envs
            callback.update_locals(locals())
            if not callback.on_step():
                return False
        callback.on_rollout_end()
        return True


__all__ = ["AsyncPPO", "Collector"]
