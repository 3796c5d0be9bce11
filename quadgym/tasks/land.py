"""``land``: descend from 1-3 m onto a pad and touch down softly (``quadgym/Land-v0``).

Start: ``land.start_height_m`` above the pad (uniform in the range), a horizontal offset of
up to ``land.start_offset_m`` and the hover start's attitude and velocity spread. The target
is a descent reference straight above the pad: it starts at the start height and sinks at
``descent_speed_m_s``, then at ``flare_speed_m_s`` below ``flare_height_m``, and keeps sinking
below the touchdown height, so that a tracking controller touches down at the flare speed
(``ref_vel``/``ref_acc`` are observed as in the track task; ``height`` is the landing gear's
height above the ground, m).

Touchdown is the first step with the gear at or below the ground (centre of mass within
``gear_height_m`` of z = 0). It ends the episode: ``landed`` (success) when the vehicle is
within ``pad_radius_m`` of the pad centre, sinks at most ``max_vertical_speed_m_s``, moves
sideways at most ``max_horizontal_speed_m_s`` and is tilted at most ``max_tilt_deg``; any
other contact is ``hard_landing`` (a crash). Ground effect (Cheeseman-Bennett) is switched on
for the simulated vehicle (``land.ground_effect``), so the last centimetres feel the cushion.

Reward: hover's terms on the error to the descent reference; a landing pays
``land.landed_bonus`` plus the ``alive`` reward of the steps left in the episode (so landing
is never worth less than hovering on to the time limit, and a crash forfeits them);
``reward.crash`` on a hard landing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from quadgym.config import check
from quadgym.dynamics import state as S
from quadgym.tasks.base import Task
from quadgym.tasks.config import TaskConfig, nonneg
from quadgym.tasks.core import velocity_world
from quadgym.tasks.observation import ObservationLayout, ObsTerm
from quadgym.tasks.registry import register
from quadgym.tasks.state import TaskState
from quadgym.tasks.termination import FLYING, GROUND


@dataclass(frozen=True)
class LandConfig:
    """The ``land`` section: start, descent reference, touchdown limits, bonus."""

    pad_xy_m: tuple[float, float] = (0.0, 0.0)
    start_height_m: tuple[float, float] = (1.0, 3.0)
    start_offset_m: float = 0.5
    gear_height_m: float = 0.1
    descent_speed_m_s: float = 0.5
    flare_height_m: float = 0.4
    flare_speed_m_s: float = 0.15
    pad_radius_m: float = 0.1
    max_vertical_speed_m_s: float = 0.25
    max_horizontal_speed_m_s: float = 0.2
    max_tilt_deg: float = 10.0
    landed_bonus: float = 20.0
    ground_effect: bool = True

    def __post_init__(self) -> None:
        low, high = self.start_height_m
        check(0 < low <= high, "land.start_height_m", "[low, high] with 0 < low <= high", low)
        for key in ("start_offset_m", "gear_height_m", "landed_bonus"):
            nonneg((f"land.{key}", getattr(self, key)))
        for key in ("descent_speed_m_s", "flare_speed_m_s", "pad_radius_m", "max_tilt_deg"):
            value = getattr(self, key)
            check(math.isfinite(value) and value > 0, f"land.{key}", "a finite number > 0", value)
        for key in ("flare_height_m", "max_vertical_speed_m_s", "max_horizontal_speed_m_s"):
            nonneg((f"land.{key}", getattr(self, key)))


@dataclass(frozen=True)
class LandTaskConfig(TaskConfig):
    """TaskConfig with the ``land`` section."""

    land: LandConfig = field(default_factory=LandConfig)


def touchdown_ok(x: np.ndarray, vel_world, cfg: LandConfig) -> np.ndarray:
    """Whether a touchdown of states ``x`` ``(16, N)`` with world velocity rows ``vel_world``
    is soft and on the pad (the ``landed`` rule)."""
    pad = cfg.pad_xy_m
    offset = np.hypot(x[S.X] - pad[0], x[S.Y] - pad[1])
    cos_tilt = np.cos(x[S.PHI]) * np.cos(x[S.THETA])
    return (
        (offset <= cfg.pad_radius_m)
        & (vel_world[2] <= cfg.max_vertical_speed_m_s)
        & (np.hypot(vel_world[0], vel_world[1]) <= cfg.max_horizontal_speed_m_s)
        & (cos_tilt >= math.cos(math.radians(cfg.max_tilt_deg)))
    )


class LandTask(Task):
    """Land on the pad; ``targets[0]`` is the descent reference, ``task_fields["start_z"]``
    the altitude it starts from (NED z, m)."""

    name = "land"
    env_id = "quadgym/Land-v0"
    config_class = LandTaskConfig
    state_fields = ("start_z",)
    reasons = ("landed", "hard_landing")
    success_reasons = ("landed",)
    summary_columns = (
        ("touch vz [m/s]", "touchdown_speed_median_m_s", "{:.2f}"),
        ("pad err [m]", "touchdown_offset_median_m", "{:.3f}"),
    )

    def __init__(self, cfg: TaskConfig, params, plant) -> None:
        plant = params if plant is None else plant
        if cfg.land.ground_effect:
            plant = plant.replace(ground_effect=True)
        super().__init__(cfg, params, plant)
        self.touch_z = -cfg.land.gear_height_m  # centre of mass at touchdown, NED

    @staticmethod
    def make_layout(cfg: TaskConfig, params) -> ObservationLayout:
        """Hover's terms, the reference velocity and acceleration, and the gear height."""
        base = ObservationLayout.from_config(cfg, params, ())
        return base.with_terms(ObsTerm("height", ("height",), 100.0))

    # ------------------------------------------------------------ the descent reference
    def reference_z(self, start_z, t):
        """Reference altitude (NED z) at time ``t``: descent, then the flare, on below."""
        c = self.cfg.land
        flare_z = self.touch_z - c.flare_height_m
        t_flare = np.maximum(flare_z - start_z, 0.0) / c.descent_speed_m_s
        fast = start_z + c.descent_speed_m_s * np.minimum(t, t_flare)
        return fast + c.flare_speed_m_s * np.maximum(t - t_flare, 0.0)

    def reference_speed(self, start_z, t):
        """Sink rate of the reference at ``t`` (NED z velocity, m/s)."""
        c = self.cfg.land
        t_flare = np.maximum(self.touch_z - c.flare_height_m - start_z, 0.0)
        t_flare = t_flare / c.descent_speed_m_s
        return np.where(t < t_flare, c.descent_speed_m_s, c.flare_speed_m_s)

    # ------------------------------------------------------------ task functions
    def initial_fields(self, rng: np.random.Generator, n: int) -> dict:
        """The start altitude of each episode (drawn first)."""
        low, high = self.cfg.land.start_height_m
        return {"start_z": self.touch_z - rng.uniform(low, high, size=n)}

    def initial(self, rng: np.random.Generator, n: int) -> TaskState:
        """Hover's start, moved to the start altitude and the pad offset."""
        state = super().initial(rng, n)
        c = self.cfg.land
        x = state.x.copy()
        offset = rng.uniform(-c.start_offset_m, c.start_offset_m, size=(2, n))
        home = np.asarray(self.cfg.target_position_m, np.float64)
        x[S.X] = x[S.X] - home[0] + c.pad_xy_m[0] + offset[0]
        x[S.Y] = x[S.Y] - home[1] + c.pad_xy_m[1] + offset[1]
        x[S.Z] = x[S.Z] - home[2] + state.task_fields["start_z"]
        targets = self._target(state.task_fields["start_z"], np.zeros(n))
        dist = np.linalg.norm(x[S.POSITION] - targets[0], axis=0)
        return state._replace(x=x, targets=targets, distance_m=dist)

    def sample_targets(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """Placeholder targets: :meth:`initial` sets the descent reference."""
        return np.zeros((1, 3, n))

    def _target(self, start_z, t) -> np.ndarray:
        pad = self.cfg.land.pad_xy_m
        z = self.reference_z(start_z, t)
        return np.array([[np.full_like(z, pad[0]), np.full_like(z, pad[1]), z]])

    def _advance(self, s: TaskState, a, rng):
        target = self._target(s.task_fields["start_z"], (s.steps + 1) * self.dt)
        return super()._advance(s._replace(targets=target), a, rng)

    def own_terminal(self, s: TaskState, rot, code):
        """``landed`` or ``hard_landing`` at the first contact of the gear with the ground."""
        x = s.x
        # the gear at or below the ground; a step through z = 0 (GROUND) is a touchdown too
        touched = ((x[S.Z] >= self.touch_z) & (code == FLYING)) | (code == GROUND)
        if not touched.any():
            return code
        soft = touchdown_ok(x, velocity_world(x, rot, self.simplified), self.cfg.land)
        code = code.copy()
        code[touched] = np.where(soft[touched], self.codes["landed"], self.codes["hard_landing"])
        return code

    def _reference_inputs(self, s: TaskState, vel, rot):
        t = s.steps * self.dt
        sink = self.reference_speed(s.task_fields["start_z"], t)
        zero = np.zeros_like(sink)
        rel = [vel[0], vel[1], vel[2] - sink]
        height = [self.touch_z - s.x[S.Z]]
        own = {"height": height}
        return rel, {"ref_vel": [zero, zero, sink], "ref_acc": [zero, zero, zero], "own": own}

    def _reward(self, s: TaskState, a, nxt: TaskState, rot, vel, code):
        """Hover's terms on the errors to the reference; a landing pays ``landed_bonus``
        plus the ``alive`` reward of the steps left, so that landing is never worth less
        than hovering on to the time limit."""
        sink = self.reference_speed(nxt.task_fields["start_z"], nxt.steps * self.dt)
        rel = [vel[0], vel[1], vel[2] - sink]
        r = super()._reward(s, a, nxt, rot, rel, code)
        left = np.maximum(self.max_steps - nxt.steps, 0)
        bonus = self.cfg.land.landed_bonus + self.cfg.reward.alive * left
        return r + bonus * (code == self.codes["landed"])

    def success(self, state, code, terminated):
        """Landed softly on the pad."""
        return code == self.codes["landed"]

    def episode_info(self, state: TaskState, done: np.ndarray) -> dict:
        """Where and how fast the vehicle touched down (valid on touchdown)."""
        x = state.x
        pad = self.cfg.land.pad_xy_m
        rot_w = np.cos(x[S.PHI]) * np.cos(x[S.THETA])
        return {
            "touchdown_offset_m": np.hypot(x[S.X] - pad[0], x[S.Y] - pad[1]),
            "touchdown_tilt_deg": np.degrees(np.arccos(np.clip(rot_w, -1.0, 1.0))),
        }

    @classmethod
    def trajectory_meta(cls, cfg: TaskConfig) -> dict:
        """The pad (centre, radius) and the gear height (touchdown metrics, flight report)."""
        land = cfg.land
        return {
            "pad_xy_m": list(land.pad_xy_m),
            "pad_radius_m": land.pad_radius_m,
            "gear_height_m": land.gear_height_m,
        }

    @classmethod
    def episode_metrics(cls, traj) -> dict[str, np.ndarray]:
        """The touchdown's sink rate (m/s, down positive) and distance from the pad centre."""
        last = traj.length
        idx = np.arange(traj.position.shape[1])
        end = traj.position[last, idx]
        touched = np.isin(traj.reason, ("landed", "hard_landing"))
        pad = np.asarray(traj.meta["pad_xy_m"])
        offset = np.linalg.norm(end[:, :2] - pad, axis=1)
        sink = traj.velocity[last, idx, 2]
        return {
            "touchdown_speed_m_s": np.where(touched, sink, np.nan),
            "touchdown_offset_m": np.where(touched, offset, np.nan),
        }


register(LandTask)
