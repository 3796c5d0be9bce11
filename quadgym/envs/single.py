"""The single-environment API: :class:`QuadVectorEnv` with ``num_envs=1``, unbatched."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from quadgym.config import ConfigError
from quadgym.envs.vector import QuadVectorEnv
from quadgym.tasks import get_task
from quadgym.tasks.config import load_task_config

_ENV_ARGS = ("config", "vehicle", "plant", "max_episode_steps", "render_envs", "autoreset_mode")


def _config_overrides(kwargs: dict) -> dict:
    """The TaskConfig fields among a QuadEnv's keyword arguments."""
    return {k: v for k, v in kwargs.items() if k not in _ENV_ARGS}


class QuadEnv(gym.Env):
    """A quadgym task on one vehicle (physics of docs/model.md; vehicle presets in
    docs/vehicles.md).

    ## Description
    A quadrotor (NED world, z down) must hold a target point (``quadgym/Hover-v0``), fly
    through a sequence of waypoints (``Waypoint-v0``), follow a moving reference r(t)
    (``Track-v0``: ``vel`` is relative to r'(t), reference terms added; docs/track.md) or
    touch down softly on a pad (``Land-v0``; docs/land.md). Every registered task has an id
    (``quadgym.env_ids()``). The simulator integrates the 12 rigid-body states and the 4 rotor
    speeds (first-order lag) with RK4 at the control rate (50 Hz by default).

    ## Action Space
    ``Box(-1, 1, (4,), float32)``; out-of-range values are clipped, NaN/inf or a wrong shape
    raise ``ValueError``. ``action_mode`` (docs/ctbr.md):

    - ``rotor`` (default): rotor-speed commands ``hover + a * (max - hover)`` per rotor
      (a = 0 hovers).
    - ``wrench``: collective thrust ``m g (1 + a0)``, body moments ``a1..3 * (max moment at
      hover)`` through the inverse mixer.
    - ``ctbr``: collective thrust ``m g (1 + a0)``, body-rate commands ``a1..3 *
      max_rate_rad_s`` through the vehicle's rate loop at the physics rate.
    - ``attitude``: collective thrust, roll and pitch ``a1..2 * max_tilt_rad``, yaw rate
      ``a3 * max_yaw_rate_rad_s``, through an attitude loop onto the rate loop.
    - ``velocity``: world velocity ``a0..2 * max_speed_m_s`` and yaw rate, through the
      cascaded PID's outer loops.

    ## Observation Space
    ``Box(-high, high, (D,), float32)`` (bounds per term, observations clipped to them); names
    in ``env.unwrapped.observation_names``, terms, slices and a decoder back to the state in
    ``env.unwrapped.observation_layout`` (:mod:`quadgym.tasks.observation` lists every term):

    | term | size | meaning |
    |---|---|---|
    | err | 3 | position minus current target, world NED, m |
    | vel | 3 | velocity (relative to a moving target), world NED, m/s |
    | attitude | 9/4/6 | rotation matrix (row-major, default), quaternion (q0>=0), Euler sin/cos |
    | rates | 3 | body rates, rad/s (gyro reading in IMU mode) |
    | rotors | 4 | (Omega/motor_gain - Omega_hover_cmd) / (Omega_cmd_max - Omega_hover_cmd) |
    | acc | 3 | accelerometer, m/s^2 (``observation.imu`` or ``observation.accelerometer``) |
    | prev_action | 4 | previous action (``observation.previous_action``, default on) |
    | next_target | 3 | next waypoint minus current (``observation.next_target``) |
    | ref_vel, ref_acc | 3, 3 | reference velocity and acceleration (track, land) |
    | lookahead | 3k | reference points ahead minus the current one, m (track) |
    | err_integral | 3 | clipped integral of err, m s (``observation.error_integral``) |
    | history | 8H | rotors and actions of the H steps before (``observation.history_steps``) |
    | height | 1 | landing gear above the ground, m (land) |

    The rotor entry equals the (rotor-mode) action at steady state, so the lag is observable.
    With ``observation.imu`` the attitude is a complementary-filter estimate from noisy gyro and
    accelerometer readings (seed section 9); ``observation.noise_std`` and ``latency`` add
    noise and delays. Observations are never NaN.

    ## Rewards
    Per step: ``alive - position*|e| + precision*exp(-|e|/precision_scale_m) - velocity*|v|
    - attitude*tilt - yaw*|psi| - body_rate*|w| - action*|a|^2 - action_rate*|a - a_prev|^2``;
    ``- crash`` once when the episode ends in a crash, ``+ waypoint`` per waypoint reached,
    ``+ progress`` per metre closed on the target in the step, ``+ land.landed_bonus`` on a
    soft landing. Weights are ``reward.*`` in the config
    (``configs/task/*.yaml``).

    ## Starting State
    Uniform around the home point ``target_position_m``: position +/- ``init.position_m``,
    roll/pitch +/- ``init.attitude_rad``, yaw +/- ``init.yaw_rad``, body velocity and rates
    likewise; rotors at hover speed (land: moved to 1-3 m above the pad).

    ## Episode End
    Termination (``info["reason"]``): ``ground`` (z > ``termination.ground_z_m``), ``flipped``
    (tilt > ``max_tilt_rad``), ``out_of_bounds`` (farther than ``max_distance_m`` from the target),
    ``nonfinite`` (state not finite), ``completed`` (waypoint: all reached), and a task's own
    (land: ``landed``, ``hard_landing``). Truncation: ``episode_s`` of simulated time
    (``reason = "time_limit"``). ``info["is_success"]``: hover - within ``success_radius_m`` at
    the time limit; waypoint - all reached; track - RMS error after ``track.transient_s`` below
    ``track.success_rms_m`` at the time limit; land - ``landed``.

    ## Arguments
    ``gym.make("quadgym/Hover-v0", **kwargs)``: any TaskConfig field (and the task's own
    section), sub-sections as dicts (``wind={"enabled": True}``, ``observation={"attitude":
    "quaternion"}``), ``config=`` a YAML path, ``vehicle=`` a vehicle name (``iron_drone``,
    ``crazyflie2``, ``racer_5in``), a YAML path, a dict of QuadrotorParams fields or a
    QuadrotorParams (``plant=`` likewise, for the simulated vehicle), ``render_mode="rgb_array"``
    or ``"human"`` (a live window drawn on every ``reset``/``step``, at ``render_fps``).
    ``gym.make_vec(..., max_episode_steps=K)`` truncates after K steps as ``gym.make`` does.

    ## Version History
    * v0: initial release.
    """

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 50}

    def __init__(self, task: str = "hover", render_mode: str | None = None, **kwargs) -> None:
        cfg = load_task_config(task, kwargs.get("config"), **_config_overrides(kwargs))
        rows = get_task(cfg.task).episode_rows(cfg)
        if rows > 1:
            raise ConfigError(
                f"task {cfg.task!r} flies {rows} drones per episode, which a single gymnasium.Env "
                f"cannot show: use gymnasium.make_vec(..., num_envs=N * {rows}) (one row per "
                "drone) or quadgym.envs.pettingzoo.FleetParallelEnv (one agent per drone)"
            )
        self.vector_env = QuadVectorEnv(
            num_envs=1, task=task, render_mode=render_mode, autoreset_mode="disabled", **kwargs
        )
        self.observation_space = self.vector_env.single_observation_space
        self.action_space = self.vector_env.single_action_space
        self.render_mode = render_mode
        self.metadata = {**self.metadata, "render_fps": self.vector_env.metadata["render_fps"]}
        self.metadata["render_modes"] = self.vector_env.metadata["render_modes"]

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Start a new episode; ``seed`` reseeds the environment's generator."""
        super().reset(seed=seed)
        obs, _ = self.vector_env.reset(seed=seed, options=options)
        if self.render_mode == "human":
            self.vector_env.render()
        return obs[0], {}

    def step(self, action):
        """Advance one control period with ``action`` of shape (4,)."""
        a = np.asarray(action)
        if a.shape != (4,):
            raise ValueError(f"action must have shape (4,), got {a.shape}")
        obs, rew, term, trunc, info = self.vector_env.step(a[None])
        out: dict[str, Any] = {}
        for key, value in info.items():
            if not key.startswith("_"):
                out[key] = value[0].item() if isinstance(value[0], np.generic) else value[0]
        if self.render_mode == "human":
            self.vector_env.render()
        return obs[0], float(rew[0]), bool(term[0]), bool(trunc[0]), out

    def render(self):
        """``rgb_array`` frame ``(H, W, 3)`` uint8, or None."""
        frames = self.vector_env.render()
        return None if frames is None else frames[0]

    def close(self) -> None:
        """Release resources."""
        self.vector_env.close()

    @property
    def state(self) -> np.ndarray:
        """Simulator state ``(16,)`` (docs/model.md order)."""
        return self.vector_env.state[0]

    @property
    def target(self) -> np.ndarray:
        """Current target, NED metres ``(3,)``."""
        return self.vector_env.target[0]

    @property
    def np_random(self) -> np.random.Generator:
        """The generator of the underlying simulator (seeded by ``reset(seed=...)``)."""
        return self.vector_env.np_random

    @np_random.setter
    def np_random(self, value: np.random.Generator) -> None:
        self.vector_env.np_random = value

    def __getattr__(self, name: str):
        if name.startswith("_") or name == "vector_env":
            raise AttributeError(name)
        return getattr(self.vector_env, name)
