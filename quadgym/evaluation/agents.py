"""One interface for every controller evaluated on a :class:`~quadgym.envs.QuadVectorEnv`.

An agent has a ``name`` and ``act(obs, env) -> actions``: ``obs`` is the env's ``(N, D)``
float32 observation, the result is ``(N, 4)`` actions in ``[-1, 1]``; ``reset(env)`` runs at
the start of every rollout. ``observes`` says what the agent reads (``"observation"``, or
``"true_state"`` for an oracle) and is recorded in the results.

* :class:`PPOAgent` - an SB3 PPO run directory (``model.zip``, ``vecnormalize.pkl``,
  ``config.yaml``; see :func:`quadgym.runs.resolve_run`), deterministic actions on
  saved-stats-normalized observations.
* model-based baselines (LQR, ...) - :mod:`quadgym.evaluation.baselines`.
"""

from __future__ import annotations

import pickle
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from quadgym.config import load_yaml
from quadgym.runs.files import RunFiles, resolve_run
from quadgym.runs.provenance import check_config_matches_model
from quadgym.runs.rundir import RunDirError
from quadgym.tasks.config import TaskConfig, resolve_vehicle_section

# observation keys that change what the err_integral entries mean, not the layout
INTEGRAL_KEYS = ("error_integral_limit_m_s", "error_integral_radius_m")


class Agent:
    """Base class: ``name`` plus ``act(obs, env)``; ``check(env)`` validates compatibility,
    ``reset(env)`` is called once at the start of every rollout."""

    name: str = "agent"
    kind: str = "agent"
    observes: str = "observation"
    design_model: str | None = None
    oracle: bool = False

    def reset(self, env) -> None:
        """Clear internal state before a rollout on ``env`` (default: stateless)."""

    def act(self, obs: np.ndarray, env) -> np.ndarray:
        """Actions ``(N, 4)`` in ``[-1, 1]`` for observations ``obs`` ``(N, D)`` of ``env``."""
        raise NotImplementedError

    def check(self, env) -> None:
        """Raise ValueError if this agent cannot act on ``env`` (default: always fine)."""

    def __repr__(self) -> str:
        return f"{type(self).__name__}(name={self.name!r})"


# --------------------------------------------------------------------------- PPO
@dataclass(frozen=True)
class ObsNormalizer:
    """The observation transform of SB3 ``VecNormalize``: ``clip((o - mean)/sqrt(var+eps))``."""

    mean: np.ndarray
    var: np.ndarray
    clip_obs: float
    epsilon: float

    @classmethod
    def from_vecnormalize(cls, vn, where: str = "VecNormalize") -> ObsNormalizer | None:
        """The (current) observation transform of a ``VecNormalize``; None if it does not
        normalize observations. Epsilon and clip are read from ``vn``, never assumed."""
        if vn is None or not getattr(vn, "norm_obs", True):
            return None
        rms = vn.obs_rms
        if isinstance(rms, dict):
            raise ValueError(f"{where}: dict observation statistics are not supported")
        return cls(
            np.array(rms.mean, dtype=np.float64),
            np.array(rms.var, dtype=np.float64),
            float(vn.clip_obs),
            float(vn.epsilon),
        )

    @classmethod
    def from_pickle(cls, path: str | Path) -> ObsNormalizer | None:
        """Read a ``VecNormalize.save`` file; None when it did not normalize observations.

        Raises:
            ValueError: the file is not a readable VecNormalize pickle (names the file).
        """
        try:
            with open(path, "rb") as fh:
                vn = pickle.load(fh)
        except OSError:
            raise
        except Exception as exc:  # unpickling raises almost anything on a corrupt file
            raise ValueError(
                f"{path} is corrupt (not a readable VecNormalize file: {type(exc).__name__}: {exc})"
            ) from exc
        if not hasattr(vn, "obs_rms"):
            raise ValueError(f"{path} is corrupt (holds a {type(vn).__name__}, not a VecNormalize)")
        return cls.from_vecnormalize(vn, where=str(path))

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        z = (np.asarray(obs, dtype=np.float64) - self.mean) / np.sqrt(self.var + self.epsilon)
        return np.clip(z, -self.clip_obs, self.clip_obs).astype(np.float32)


class PPOAgent(Agent):
    """A trained SB3 policy: normalizes observations with the saved stats, deterministic actions.

    ``kind = "ppo"``; it observes only the observation.

    Args:
        model: an SB3 model (anything with ``predict`` and ``observation_space``).
        normalizer: the saved VecNormalize observation transform, or None.
        task_config: the TaskConfig the policy was trained on (for :meth:`check`), or None.
        name: display name.
        vehicle: the QuadrotorParams it was trained with (from the run's config.yaml, by
            value), or None (unknown).
    """

    kind = "ppo"

    def __init__(
        self,
        model,
        normalizer: ObsNormalizer | None = None,
        task_config: TaskConfig | None = None,
        name: str = "ppo",
        vehicle=None,
    ) -> None:
        self.model = model
        self.normalizer = normalizer
        self.vehicle = vehicle  # QuadrotorParams the run trained with (by value), or None
        self.task_config = task_config
        self.name = name
        self.files: RunFiles | None = None
        self.run_config: dict[str, Any] = {}
        self._train_obs_names: list[str] | None = None
        self._checked: set[int] = set()

    @classmethod
    def from_run(
        cls,
        run_dir: str | Path,
        best: bool = False,
        name: str | None = None,
        device: str = "cpu",
        allow_unnormalized: bool = False,
    ) -> PPOAgent:
        """Load a run directory (see :func:`resolve_run`); ``best`` picks ``best/``.

        Raises:
            FileNotFoundError: no model, or the run normalized observations
                (``train.normalize_obs``, default true) but its ``vecnormalize.pkl`` is gone
                and ``allow_unnormalized`` is false (the policy would see raw observations).
            ValueError: a corrupt ``vecnormalize.pkl``, a model that cannot be loaded, or
                statistics that do not fit the policy.
        """
        from stable_baselines3 import PPO

        files = resolve_run(run_dir, best)
        run_config, task_config, vehicle = _read_run_config(files)
        normalizer = _saved_normalizer(files, run_config, allow_unnormalized)
        try:
            model = PPO.load(str(files.model), device=device)
        except Exception as exc:  # zipfile, pickle, torch: a corrupt or foreign model file
            raise ValueError(f"cannot load the model {files.model}: {exc}") from exc
        dim = int(np.prod(model.observation_space.shape))
        if normalizer is not None and normalizer.mean.shape != (dim,):
            raise ValueError(
                f"{files.vecnormalize}: statistics have shape {normalizer.mean.shape}"
                f" but the policy observes {dim} values"
            )
        label = name or f"ppo-{files.run_dir.name}" + ("-best" if files.best else "")
        agent = cls(model, normalizer, task_config, label, vehicle)
        agent.files = files
        agent.run_config = run_config
        return agent

    def train_observation_names(self, vehicle=None) -> list[str] | None:
        """Observation layout of the training env (from its config), or None if unknown;
        ``vehicle`` stands in for an unknown training vehicle (the layout does not use it)."""
        if self._train_obs_names is None and self.task_config is not None:
            from quadgym.envs import QuadVectorEnv
            from quadgym.tasks import get_task

            rows = get_task(self.task_config.task).episode_rows(self.task_config)
            env = QuadVectorEnv(rows, config=self.task_config, vehicle=self.vehicle or vehicle)
            self._train_obs_names = list(env.observation_names)
            env.close()
        return self._train_obs_names

    def check(self, env) -> None:
        """Observation size/layout and action meaning must match the training env."""
        space = self.model.observation_space
        want = env.single_observation_space.shape
        if tuple(space.shape) != tuple(want):
            raise ValueError(
                f"policy {self.name!r} observes shape {tuple(space.shape)} but the env gives "
                f"{tuple(want)} (observation config {env.cfg.observation}); evaluate with the "
                "run's env config"
            )
        act_shape = getattr(self.model.action_space, "shape", None)
        if act_shape is not None and tuple(act_shape) != tuple(env.single_action_space.shape):
            raise ValueError(
                f"policy {self.name!r} outputs actions of shape {tuple(act_shape)}, "
                f"the env expects {env.single_action_space.shape}"
            )
        if self.task_config is not None:
            names = self.train_observation_names(env.params)
            if names != list(env.observation_names):
                diff = [
                    (i, a, b)
                    for i, (a, b) in enumerate(zip(names, env.observation_names))
                    if a != b
                ]
                raise ValueError(
                    f"policy {self.name!r} was trained on a different observation "
                    f"layout (first differences (index, trained, env): {diff[:3]})"
                )
            self._check_integral(env.cfg.observation)
            if self.task_config.action_mode != env.cfg.action_mode:
                raise ValueError(
                    f"policy {self.name!r} was trained with action_mode="
                    f"{self.task_config.action_mode!r}, the env uses {env.cfg.action_mode!r}"
                )
        self._checked.add(id(env))

    def _check_integral(self, seen) -> None:
        """The error integral's clip and radius shape what the ``int_*`` entries mean without
        changing the layout: a policy flown with other values sees another quantity."""
        trained = self.task_config.observation
        if not trained.error_integral:
            return
        for key in INTEGRAL_KEYS:
            want, got = getattr(trained, key), getattr(seen, key)
            if want != got:
                raise ValueError(
                    f"policy {self.name!r} was trained with observation.{key}={want}, the env "
                    f"has {got}: evaluate with --set observation.{key}={want}"
                )

    def act(self, obs: np.ndarray, env) -> np.ndarray:
        """Deterministic ``model.predict`` on normalized observations."""
        if id(env) not in self._checked:
            self.check(env)
        x = obs if self.normalizer is None else self.normalizer(obs)
        actions, _ = self.model.predict(x, deterministic=True)
        return np.asarray(actions, dtype=np.float32).reshape(len(obs), -1)


def _normalized_obs(run_config: dict[str, Any]) -> bool:
    """``train.normalize_obs`` of a quadgym-train config (its default is true)."""
    train = run_config.get("train") or {}
    return bool(train.get("normalize_obs", True)) if isinstance(train, dict) else True


def _read_run_config(files: RunFiles) -> tuple[dict[str, Any], TaskConfig | None, Any]:
    """``(config.yaml as a dict, its TaskConfig, its vehicle)`` of a run; ``({}, None, None)``
    with a warning when it has none. A config.yaml that disagrees with its model is a
    ValueError."""
    from quadgym.envs import load_task_config

    if files.config is None:
        warnings.warn(
            f"{files.run_dir} has no config.yaml: the policy's task config is "
            "unknown, only the observation size is checked",
            stacklevel=3,  # the caller of PPOAgent.from_run
        )
        return {}, None, None
    run_config = load_yaml(files.config)
    try:
        check_config_matches_model(run_config, files.model, str(files.config))
    except RunDirError as exc:
        raise ValueError(str(exc)) from None
    if "env" not in run_config:
        return run_config, None, None
    task_config = load_task_config(config=run_config["env"])
    return run_config, task_config, resolve_vehicle_section(run_config.get("vehicle"), task_config)


def _saved_normalizer(
    files: RunFiles, run_config: dict[str, Any], allow_unnormalized: bool
) -> ObsNormalizer | None:
    """The run's saved observation transform; a run that normalized observations but lost
    its statistics is refused unless ``allow_unnormalized``."""
    if files.vecnormalize is not None:
        return ObsNormalizer.from_pickle(files.vecnormalize)
    if files.config is not None and _normalized_obs(run_config) and not allow_unnormalized:
        raise FileNotFoundError(
            f"{files.config} has train.normalize_obs: true but "
            f"{files.model.parent / 'vecnormalize.pkl'} is missing; without it the policy "
            "sees raw observations (allow with --allow-unnormalized)"
        )
    return None
