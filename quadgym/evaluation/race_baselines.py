"""Classical racing baselines: the minimum-snap plan through the track, flown by a tracker.

What a control engineer builds for Race-v0 (docs/racing.md "Classical racing"): the fastest
feasible minimum-snap trajectory through the gate centres of the episode's nominal track
(:func:`quadgym.controllers.minsnap.plan_track` under the tracker's tilt limit: 0.25 rad for
the LQR / LQI, whose lag of 0.2-0.3 m clips a frame at 0.35 rad on figure8 and technical,
0.35 rad for the MPC; Mellinger and Kumar
2011, Richter, Bry and Roy 2013), tracked by the flatness-feedforward LQR / LQI or by the
linear time-varying MPC. The agent reads only the observation and the course it knows: in
the world frame (``race.observation_frame: world``) ``err`` is the position relative to the
track's start (Race-v0's target), so the absolute state is the decoded state plus the env's
start; in the body frame the next gate's centre and normal and the gravity direction, all
three seen from the body, against that gate's pose on the nominal track give the attitude
and the position (:func:`world_state_from_body`; which gate is next is the race's gate
counter, as a race system tells a racer). Time is counted from the rollout's reset. Each
env's track is the nominal one its episode drew, as a racer knows it (the task field
``track_index`` into the pool of :class:`~quadgym.tasks.race_tracks.RaceTracks`: the named
track at levels 0-2, the episode's random track at level 3); level-2 perturbations are not
known to it. The ``-surveyed`` agents know them: they plan each env's track as its episode
moved it and read the next gate's pose from it, as a team that surveys the gates before
the race (the same knowledge a policy has of the next gates, which it observes).

Plans take seconds, so each (track, vehicle, limits) is planned once per process and kept;
a level-3 evaluation plans every pool track its episodes drew, and the references of the
envs flying one plan are evaluated together.
"""

from __future__ import annotations

import warnings

import numpy as np

from quadgym.controllers.minsnap import Limits, RacePlan, plan_track
from quadgym.dynamics import QuadrotorParams
from quadgym.dynamics import state as S
from quadgym.evaluation.agents import Agent
from quadgym.geometry.batch import GT
from quadgym.tasks.observation import ObservationLayout
from quadgym.tasks.race_events import COUNTER

_PLANS: dict[tuple, RacePlan] = {}


def cached_plan(track, params: QuadrotorParams, limits: Limits) -> RacePlan:
    """:func:`plan_track` of ``track``, computed once per (track, vehicle, limits); on a
    track where no allocation keeps the clearance margin (random tracks can have one), the
    clearest one (``best_effort``): the episode is flown and judged like any other."""
    key = (repr(track), repr(params), limits)
    if key not in _PLANS:
        _PLANS[key] = plan_track(track, params, limits, best_effort=True)
    return _PLANS[key]


def _triad(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``(N, 3, 3)``: columns ``a``, ``a x b / |a x b|`` and their cross product (unit ``a``)."""
    t2 = np.cross(a, b)
    t2 /= np.linalg.norm(t2, axis=1, keepdims=True)
    return np.stack([a, t2, np.cross(a, t2)], axis=-1)


def world_state_from_body(
    layout: ObservationLayout, obs: np.ndarray, centre_w: np.ndarray, normal_w: np.ndarray
) -> np.ndarray:
    """The world-frame state ``(N, 16)`` from body-frame race observations ``(N, D)``, given
    the world centre and normal ``(N, 3)`` of each env's next gate.

    Gravity ``g_b = R^T e_z`` and the gate normal ``n_b = R^T n_w`` as observed fix R (the
    triad of two known directions; a gate's normal is never vertical), the observed centre
    ``c_b = R^T (c_w - p)`` then gives ``p = c_w - R c_b``, and ``v = R v_b``. Exact up to the
    float32 rounding of the observation.
    """
    obs = np.atleast_2d(np.asarray(obs, dtype=np.float64))
    sl, n = layout.slices, obs.shape[0]
    gate = obs[:, sl["gates"]].reshape(n, -1, 6)[:, 0]
    g_b = obs[:, sl["gravity"]] / np.linalg.norm(obs[:, sl["gravity"]], axis=1, keepdims=True)
    down = np.broadcast_to([0.0, 0.0, 1.0], (n, 3))
    rot = _triad(down, normal_w) @ np.swapaxes(_triad(g_b, gate[:, 3:]), 1, 2)  # R = W B^T
    state = np.empty((n, S.STATE_DIM))
    state[:, S.POSITION] = centre_w - np.einsum("nij,nj->ni", rot, gate[:, :3])
    state[:, S.PHI] = np.arctan2(rot[:, 2, 1], rot[:, 2, 2])
    state[:, S.THETA] = -np.arcsin(np.clip(rot[:, 2, 0], -1.0, 1.0))
    state[:, S.PSI] = np.arctan2(rot[:, 1, 0], rot[:, 0, 0])
    v_b = obs[:, sl["body_vel"]]  # the state's slots: u v w, or v = R v_b (simplified model)
    state[:, S.BODY_VELOCITY] = np.einsum("nij,nj->ni", rot, v_b) if layout.simplified else v_b
    state[:, S.BODY_RATES] = obs[:, sl["rates"]]
    state[:, S.ROTORS] = (obs[:, sl["rotors"]] + layout.rotor_offset) / layout.rotor_gain
    return state


class MinSnapRaceAgent(Agent):
    """A tracker on the minimum-snap plan of the env's track (module docstring).

    Args:
        tracker: a controller with ``act(state, position, yaw, reference=...)`` (rad/s).
        name: display name.
        params: the design vehicle (planning and the tracker's model).
        tilt_rad: the plan's tilt limit.
        horizon: the reference horizon in control steps (MPC), or None.
        surveyed: plan and localize on each env's track as its episode moved it (level 2),
            not on the nominal one.
    """

    kind = "controller"
    observes = "observation"
    design_model = "nominal"

    def __init__(
        self,
        tracker,
        name: str,
        params: QuadrotorParams,
        tilt_rad: float,
        horizon,
        surveyed: bool = False,
    ):
        self.tracker, self.name, self.params = tracker, name, params
        self.tilt_rad, self.horizon, self.surveyed = tilt_rad, horizon, surveyed
        self.groups: list[tuple[RacePlan, np.ndarray]] = []  # (plan, its env rows)
        self.start = np.zeros((1, 3))
        self.index = np.zeros(1, dtype=np.int64)  # each env's pool track
        self.step = 0

    def check(self, env) -> None:
        """The race task and the tracker's dt."""
        if getattr(env.cfg, "race", None) is None:
            raise ValueError(f"controller {self.name!r} flies the race task only (--task race)")
        dt = getattr(self.tracker, "dt", None) or getattr(
            getattr(self.tracker, "controller", None), "dt", None
        )
        if dt is not None and abs(dt - env.dt) > 1e-12:
            raise ValueError(f"controller {self.name!r} was built for dt = {dt} s, env {env.dt}")

    def reset(self, env) -> None:
        """Plan (or reuse the plans of) the nominal tracks the envs drew; clear the tracker."""
        world, fields = env.task_core.world, env.task_state.task_fields
        index = np.asarray(fields["track_index"], dtype=np.int64)
        limits = Limits(max_tilt_rad=self.tilt_rad, vehicle_radius_m=env.cfg.race.vehicle_radius_m)
        if self.surveyed and world.perturbs:  # every env's own track: planned once, here
            batch = env.task_core.tracks(fields)
            self.groups = [
                (
                    plan_track(
                        batch.track(i, world.tracks[k]), self.params, limits, best_effort=True
                    ),
                    [i],
                )
                for i, k in enumerate(index)
            ]
        else:
            self.groups = [
                (cached_plan(world.tracks[i], self.params, limits), np.flatnonzero(index == i))
                for i in np.unique(index)
            ]
        short = sum(plan.clearance_m < limits.clearance_m for plan, _ in self.groups)
        if short:
            warnings.warn(
                f"controller {self.name!r}: on {short} of {len(self.groups)} tracks no min-snap "
                f"plan keeps the {limits.clearance_m} m clearance margin; flying the clearest",
                stacklevel=2,
            )
        self.start, self.index = world.pool_starts[index, :3], index
        self.step = 0
        reset = getattr(self.tracker, "reset", None)
        if reset is not None:
            reset(np.ones(env.num_envs, dtype=bool))

    def reference(self, t: np.ndarray, dt: float) -> dict[str, np.ndarray]:
        """Each env's reference at times ``t`` ``(N,)`` on its own plan (with the MPC's
        horizon): one evaluation per plan, over the rows that fly it."""
        out: dict[str, np.ndarray] = {}
        for plan, rows in self.groups:
            traj, at = plan.trajectory, t[rows]
            part = traj.horizon(at, self.horizon, dt) if self.horizon else traj.reference(at)
            for key, value in part.items():
                if key not in out:
                    out[key] = np.empty((t.size, *value.shape[1:]))
                out[key][rows] = value
        return out

    def world_state(self, obs: np.ndarray, env) -> np.ndarray:
        """The world-frame state ``(N, 16)`` of the observation (module docstring)."""
        layout = env.observation_layout
        if env.cfg.race.observation_frame == "world":
            state = layout.decode_state(np.asarray(obs))
            state[:, S.POSITION] += self.start
            return state
        fields, world = env.task_state.task_fields, env.task_core.world
        counter = fields["race"][COUNTER].astype(np.int64)
        if self.surveyed:  # the gates where they stand: the env's own batch
            batch, rows = env.task_core.tracks(fields), np.arange(counter.size)
        else:  # where the nominal track has them
            batch, rows = world.pool, self.index
        table = batch.gate_table[:, rows * batch.num_gates + counter % batch.num_gates]
        centre, normal = table[GT["cx"] : GT["cz"] + 1].T, table[GT["r00"] : GT["r20"] + 1].T
        return world_state_from_body(layout, obs, centre, normal)

    def act(self, obs: np.ndarray, env) -> np.ndarray:
        """The tracker's rotor commands on the plan at the rollout time, as actions."""
        state = self.world_state(obs, env)
        ref = self.reference(np.full(state.shape[0], self.step * env.dt), env.dt)
        cmd = self.tracker.act(state, ref["position"], ref["yaw"], reference=ref)
        self.step += 1
        return env.rotor_command_to_action(cmd)
