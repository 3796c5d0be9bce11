"""``race``: fly through the gates of a track in order, among obstacles (``quadgym/Race-v0``).

The world is :mod:`quadgym.geometry` (docs/racing.md): a track from ``race.track`` (a packaged
name in ``configs/track/`` or a path), each env's gates, poles and boxes kept as task fields
(so level 2 and 3 give every env its own track). The episode starts at the track's start
pose (the ``init`` spread around it) and the target is that start point: ``err`` is the
position in the track's frame (origin at the start), ``vel`` the world velocity.

Every physics substep is integrated one by one (as the fleet task does) and the stack of
substep positions goes to :func:`~quadgym.geometry.gate_passes` (forward through the next
gate's opening shrunk by ``race.vehicle_radius_m``, in order) and
:func:`~quadgym.geometry.contacts` (a sphere of that radius swept against the frames, poles,
boxes and the ground; the track's clearance grid skips the envs far from every solid):
:mod:`quadgym.tasks.race_events`. A contact ends the episode ``collision``
(``info["collision_kind"]`` names the solid: gate_frame, pole, box, ground; a contact wins
over a pass in the same step); all gates of all laps end it ``completed`` (success); else
the time limit. The ``race`` section is :mod:`quadgym.tasks.race_config`; the envs' tracks
(task fields, the pool, the batches the checks read) :mod:`quadgym.tasks.race_tracks`.

Levels (``race.level``, cumulative, after the LSY drone-racing levels):
0 the nominal track and vehicle; 1 the vehicle randomized by the ``randomization`` section
(mass, inertia, tau_motor, ...; the section is the switch, so evaluation turns it off);
2 plus every env's gates and obstacles moved per episode by ``race.perturbation``
(:func:`~quadgym.geometry.perturb`, seeded by the env's RNG). The perturbation is training
randomization: it is drawn only while the ``randomization`` section randomizes something,
so ``quadgym evaluate`` (which switches that section off) flies the nominal track unless
``--keep-randomization`` or an explicit ``--set randomization.*`` asks for it; 3 a random
track per episode, drawn from a pool of ``race.random_pool`` tracks generated from
``race.random_seed`` by ``race.generator`` (another seed: tracks never seen).

Training starts (``race.random_start``, training only): that share of the episodes starts on
a random leg of the env's track (the straight line to its gate, or with
``race.random_start_path: curve`` a curve along the gates' normals), heading along it with the
counter at its gate, flying at up to ``race.random_start_speed_m_s``
(:func:`~quadgym.tasks.race_tracks.leg_starts`);
evaluations fly without it (:func:`quadgym.tasks.config.for_evaluation`).

Observation: the usual layout (``race.observation_frame: world``) or, with ``body``, the
usual layout without its world-frame terms ``err``, ``vel`` and ``attitude`` and with
``height`` (-z, m), ``body_vel`` (u v w, m/s) and ``gravity`` (the body-frame direction of
world down, ``R^T e_z``) first: what is left is invariant to where the track lies and which
way it points, so a leg the policy has learned is the same leg anywhere on any track; plus
``gates`` (the next ``race.next_gates`` gates' centre and
normal in the body frame, :func:`~quadgym.geometry.next_gates_body`), ``obstacles`` (the
nearest ``race.obstacles`` poles/boxes: body-frame vector to the closest point and its
distance) and, with ``race.range_rays`` K > 0, ``rays`` (K body-frame range readings,
:func:`~quadgym.geometry.range_sensor`, directions on a Fibonacci sphere).

Reward (``race.reward``), after Song et al., "Reaching the limit in autonomous racing",
Science Robotics 2023, eq. 2: ``progress * (d_{t-1} - d_t)`` with d the distance to the
centre of the gate that was next at the start of the step (plus ``beyond`` times the
distance past its plane on the exit side: a vehicle that went by a gate without passing it
then earns its way back to the approach side, where by the distance alone the gate's centre
seen from behind is as good as from the front), ``+ gate`` per gate passed,
``- body_rate * |w|``, ``- collision`` once on a crash (collision, flip, out of bounds).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from quadgym.dynamics import QuadrotorDynamics
from quadgym.dynamics import state as S
from quadgym.dynamics.frames import body_components, velocity_state
from quadgym.geometry import (
    KINDS,
    TrackBatch,
    fibonacci_directions,
    range_sensor,
)
from quadgym.geometry.batch import GT
from quadgym.geometry.sensing import nearest_obstacle_rows, next_gate_rows
from quadgym.tasks.base import Task
from quadgym.tasks.config import TaskConfig
from quadgym.tasks.core import fly_substeps, norm3, rotation_rows
from quadgym.tasks.observation import WORLD_TERMS, ObservationLayout, ObsTerm
from quadgym.tasks.race_config import RaceConfig, RaceRewardConfig, RaceTaskConfig
from quadgym.tasks.race_events import (
    CLEARANCE,
    COUNTER,
    KIND,
    SPEED,
    episode_info,
    episode_metrics,
    initial_stats,
    step_events,
)
from quadgym.tasks.race_tracks import (
    BOX_ROWS,
    GATE_ROWS,
    POLE_ROWS,
    TRACK_FIELDS,
    RaceTracks,
    leg_starts,
    pack_tracks,
    take,
    unpack_tracks,
)
from quadgym.tasks.registry import register
from quadgym.tasks.state import TaskState
from quadgym.tasks.termination import COMPLETED, FLYING

__all__ = [  # the names importable from here since the section, tracks and events moved out
    "BOX_ROWS",
    "CLEARANCE",
    "COUNTER",
    "GATE_ROWS",
    "KIND",
    "POLE_ROWS",
    "SPEED",
    "RaceConfig",
    "RaceRewardConfig",
    "RaceTask",
    "RaceTaskConfig",
    "fibonacci_directions",
    "pack_tracks",
    "take",
    "unpack_tracks",
]


BODY_TERMS = (
    ObsTerm("height", ("height",), 100.0),
    ObsTerm("body_vel", ("u", "v", "w"), 100.0),
    ObsTerm("gravity", ("g_x", "g_y", "g_z"), 1.0),
)
"""``race.observation_frame: body``: the terms in place of :data:`WORLD_TERMS`."""


def _rows(values, n: int) -> np.ndarray:
    """``(k, n)`` float64 from k rows that may be floats (constant entries of R)."""
    return np.stack([np.broadcast_to(np.asarray(v, np.float64), (n,)) for v in values])


def _matrices(rot, n: int) -> np.ndarray:
    """The 9 row-major entries of R (``rotation_rows``) -> ``(n, 3, 3)`` body-to-world."""
    return _rows(rot, n).T.reshape(n, 3, 3)


class RaceTask(Task):
    """Race through the gates (module docstring)."""

    name = "race"
    env_id = "quadgym/Race-v0"
    config_class = RaceTaskConfig
    state_fields = (
        *TRACK_FIELDS,
        "start",
        "start_velocity",
        "track_index",
        "race",
        "lap_end_s",
    )
    reasons = ("collision",)
    summary_columns = (
        ("complete", "completion_mean", "{:.2f}"),
        ("lap med [s]", "lap_time_median_s", "{:.2f}"),
        ("gates", "gates_passed_mean", "{:.1f}"),
        ("clear med [m]", "min_clearance_median_m", "{:.3f}"),
        ("v max [m/s]", "max_speed_median_m_s", "{:.1f}"),
    )

    def __init__(self, cfg: TaskConfig, params, plant) -> None:
        super().__init__(cfg, params, plant)
        rc = self.race = cfg.race
        self.world = RaceTracks(rc, perturbs=rc.level >= 2 and self.randomization is not None)
        self.track, self.laps = self.world.track, self.world.laps
        self.pool, self.pool_starts = self.world.pool, self.world.pool_starts
        self.total_gates = self.pool.num_gates * self.laps
        self.substeps = cfg.physics_substeps
        h = cfg.dt / cfg.physics_substeps
        self.substep_dynamics = QuadrotorDynamics(self.plant, h, 1, cfg.integrator)
        self.collision_code = self.codes["collision"]
        self.rays = fibonacci_directions(rc.range_rays) if rc.range_rays else None

    @staticmethod
    def make_layout(cfg: TaskConfig, params) -> ObservationLayout:
        """The usual terms (body frame: :data:`BODY_TERMS` in place of :data:`WORLD_TERMS`)
        plus ``gates``, ``obstacles`` and (K > 0) ``rays``."""
        rc = cfg.race
        base = ObservationLayout.from_config(cfg, params)
        if rc.observation_frame == "body":
            kept = tuple(t for t in base.terms if t.name not in WORLD_TERMS)
            base = dataclasses.replace(base, terms=(*BODY_TERMS, *kept))
        gate_names = tuple(
            f"gate{j}_{e}"
            for j in range(1, rc.next_gates + 1)
            for e in ("cx", "cy", "cz", "nx", "ny", "nz")
        )
        terms = [ObsTerm("gates", gate_names, 100.0)]
        if rc.obstacles:
            names = tuple(
                f"obs{j}_{e}" for j in range(1, rc.obstacles + 1) for e in ("dx", "dy", "dz", "d")
            )
            terms.append(ObsTerm("obstacles", names, max(100.0, rc.obstacle_range_m)))
        if rc.range_rays:
            names = tuple(f"ray{j}" for j in range(rc.range_rays))
            terms.append(ObsTerm("rays", names, rc.range_max_m))
        return base.with_terms(*terms)

    # ------------------------------------------------------------ episodes
    def initial_fields(self, rng: np.random.Generator, n: int) -> dict:
        """Each env's track (level 3: drawn from the pool; level 2: perturbed), its start
        (with ``race.random_start``, a share of them on the track's legs: training only)."""
        rc = self.race
        tracks, idx = self.world.initial_fields(rng, n)
        start, stats = self.pool_starts[idx].T.copy(), initial_stats(n, rc.max_clearance_m)
        velocity = np.zeros((3, n))
        if rc.random_start > 0.0:
            batch = self.world.batch(tracks)
            start, stats[COUNTER], velocity = leg_starts(
                batch,
                rng,
                start,
                rc.random_start,
                self.laps,
                rc.vehicle_radius_m,
                rc.random_start_speed_m_s,
                rc.random_start_path,
            )
        return tracks | {
            "start": start,
            "start_velocity": velocity,
            "track_index": idx,  # into the pool (world.tracks): the nominal track flown
            "race": stats,
            "lap_end_s": np.full((self.laps, n), np.nan),
        }

    def sample_targets(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """A placeholder: :meth:`place_episodes` puts the start in (no draw)."""
        return np.zeros((1, 3, n))

    def place_episodes(self, own: dict, targets: np.ndarray, x: np.ndarray):
        """The start pose (the init spread around it) is the target."""
        home = np.asarray(self.cfg.target_position_m, np.float64)[:, None]
        start = own["start"]
        x[S.POSITION] += start[:3] - home
        x[S.PSI] += start[3]
        rot = rotation_rows(x[S.EULER])
        x[S.BODY_VELOCITY] += velocity_state(own["start_velocity"], rot, self.simplified)
        return start[None, :3].copy(), x

    def reset_envs(self, state: TaskState, idx: np.ndarray, fresh: TaskState) -> TaskState:
        """As every task's, but at levels 0-1 the track fields (the one nominal track in
        every column) are kept as they are instead of copied with the new columns."""
        if self.world.per_env:
            return super().reset_envs(state, idx, fresh)
        kept = {k: state.task_fields[k] for k in TRACK_FIELDS}

        def without_tracks(s: TaskState) -> TaskState:
            return s._replace(task_fields={k: v for k, v in s.task_fields.items() if k not in kept})

        out = super().reset_envs(without_tracks(state), idx, without_tracks(fresh))
        return out._replace(task_fields=kept | out.task_fields)

    def tracks(self, fields: dict) -> TrackBatch:
        """The envs' TrackBatch (:meth:`~quadgym.tasks.race_tracks.RaceTracks.batch`)."""
        return self.world.batch(fields)

    # ------------------------------------------------------------ physics and events
    def _actuate(self, s: TaskState, a):
        """The substeps one by one (the fleet's loop); gates and contacts on their stack."""
        x, nonfinite, integral, queue, path = fly_substeps(self, s, a)
        path = np.ascontiguousarray(path.transpose(0, 2, 1))  # (S + 1, N, 3), as geometry reads
        f = s.task_fields
        clock = (s.steps, self.dt, self.dt / self.substeps)
        batch, grid = self.tracks(f), self.world.grid
        events = step_events(batch, f, path, self.race, self.total_gates, clock, grid)
        return x, nonfinite, integral, queue, events

    def _advance(self, s: TaskState, a, rng):
        nxt, rot, vel = super()._advance(s, a, rng)
        stats = nxt.task_fields["race"]
        stats[SPEED] = np.maximum(stats[SPEED], norm3(vel))  # a fresh copy (step_events)
        return nxt, rot, vel

    # ------------------------------------------------------------ ends, reward, observation
    def own_terminal(self, s: TaskState, rot, code: np.ndarray) -> np.ndarray:
        """``collision`` on a contact, ``completed`` after every gate of every lap."""
        stats = s.task_fields["race"]
        code[(stats[COUNTER] >= self.total_gates) & (code == FLYING)] = COMPLETED
        code[stats[KIND] > 0] = self.collision_code
        return code

    def _reward(self, s: TaskState, a, nxt: TaskState, rot, vel, code) -> np.ndarray:
        """Progress to the gate that was next, gate bonus, body-rate and crash penalties."""
        w = self.race.reward
        batch = self.tracks(s.task_fields)
        before = s.task_fields["race"][COUNTER].astype(np.int64)
        column = np.arange(s.num_envs) * batch.num_gates + before % batch.num_gates
        centre = np.take(batch.gate_table[GT["cx"] : GT["cz"] + 1], column, axis=1)
        if w.beyond:
            normal = np.take(batch.gate_table[GT["r00"] : GT["r20"] + 1], column, axis=1)

        def distance(x):  # to the centre, plus the reward's charge for the exit side
            rel = x[S.POSITION] - centre
            if not w.beyond:
                return norm3(rel)
            return norm3(rel) + w.beyond * np.maximum(np.einsum("in,in->n", rel, normal), 0.0)

        d_prev, d_now = distance(s.x), distance(nxt.x)
        passed = nxt.task_fields["race"][COUNTER] - before
        rate = norm3(nxt.x[S.BODY_RATES])
        return (
            w.progress * (d_prev - d_now)
            + w.gate * passed
            - w.body_rate * rate
            - w.collision * self.crashed(code)
        )

    def _reference_inputs(self, s: TaskState, vel, rot):
        """The ``gates``, ``obstacles`` and ``rays`` rows (module docstring), env last, the
        first two in the body frame straight from their compiled loops."""
        x, rc, n = s.x, self.race, s.num_envs
        batch = self.tracks(s.task_fields)
        pos, entries = x[S.POSITION], _rows(rot, n)
        gate = s.task_fields["race"][COUNTER]
        own = {"gates": next_gate_rows(batch, gate, pos, entries, rc.next_gates)}
        if rc.observation_frame == "body":
            own["height"] = -x[S.POSITION][2:3]
            own["body_vel"] = _rows(body_components(rot, vel), n)
            own["gravity"] = _rows(rot[6:9], n)
        if rc.obstacles:
            own["obstacles"] = nearest_obstacle_rows(
                batch, pos, entries, rc.obstacles, rc.obstacle_range_m
            )
        if self.rays is not None:
            matrices = _matrices(rot, n)
            own["rays"] = range_sensor(batch, pos.T, matrices, self.rays, rc.range_max_m).T
        return vel, {"own": own}

    def success(self, state, code, terminated):
        """Every gate of every lap passed without a contact."""
        return code == COMPLETED

    # ------------------------------------------------------------ info and metrics
    def episode_info(self, state: TaskState, done: np.ndarray) -> dict:
        """Gates passed, laps, mean lap time, race time, min clearance, max speed
        (:func:`~quadgym.tasks.race_events.episode_info`)."""
        f = state.task_fields
        return episode_info(f["race"], f["lap_end_s"], self.total_gates)

    def info(self, state: TaskState, code=None, done=None) -> dict:
        """The end-of-episode info plus ``collision_kind`` (a name of geometry.KINDS)."""
        out = super().info(state, code, done)
        done = out["_reason"]
        kind = np.full(done.shape, "", dtype=object)
        codes = state.task_fields["race"][KIND, done].astype(np.int64)
        kind[done] = np.asarray(KINDS, dtype=object)[codes]
        out["collision_kind"] = kind
        out["_collision_kind"] = done.copy()
        return out

    def episode_world(self, state: TaskState) -> dict[str, np.ndarray]:
        """Each env's track: the :class:`~quadgym.geometry.TrackBatch` arrays (``gate_center_m``
        ``(N, G, 3)``, ...) and ``start`` ``(N, 4)`` (NED m, yaw rad)."""
        batch = self.tracks(state.task_fields)
        names = [f.name for f in dataclasses.fields(batch) if f.name != "laps"]
        out = {k: np.array(getattr(batch, k)) for k in names}
        return out | {"start": state.task_fields["start"].T.copy()}

    def progress(self, state: TaskState) -> np.ndarray:
        """Gates passed so far ``(N,)`` (all laps counted)."""
        return state.task_fields["race"][COUNTER].astype(np.int64)

    @classmethod
    def trajectory_meta(cls, cfg: TaskConfig) -> dict:
        """Laps and the vehicle sphere: what a video or plot of the recorded world needs."""
        rc = cfg.race
        return {"laps": rc.nominal_track.laps, "vehicle_radius_m": rc.vehicle_radius_m}

    @classmethod
    def episode_metrics(cls, traj) -> dict[str, np.ndarray]:
        """Completion, lap time, gates, clearance, max speed, collisions by kind
        (:func:`~quadgym.tasks.race_events.episode_metrics`)."""
        return episode_metrics(traj)


register(RaceTask)
