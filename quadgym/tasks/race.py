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
boxes and the ground). A contact ends the episode ``collision`` (``info["collision_kind"]``
names the solid: gate_frame, pole, box, ground; a contact wins over a pass in the same step);
all gates of all laps end it ``completed`` (success); else the time limit.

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

Observation: the usual layout plus ``gates`` (the next ``race.next_gates`` gates' centre and
normal in the body frame, :func:`~quadgym.geometry.next_gates_body`), ``obstacles`` (the
nearest ``race.obstacles`` poles/boxes: body-frame vector to the closest point and its
distance) and, with ``race.range_rays`` K > 0, ``rays`` (K body-frame range readings,
:func:`~quadgym.geometry.range_sensor`, directions on a Fibonacci sphere).

Reward (``race.reward``), after Song et al., "Reaching the limit in autonomous racing",
Science Robotics 2023, eq. 2: ``progress * (d_{t-1} - d_t)`` with d the distance to the
centre of the gate that was next at the start of the step, ``+ gate`` per gate passed,
``- body_rate * |w|``, ``- collision`` once on a crash (collision, flip, out of bounds).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from quadgym.config import ConfigError
from quadgym.dynamics import QuadrotorDynamics
from quadgym.dynamics import state as S
from quadgym.geometry import (
    KINDS,
    GeneratorConfig,
    PerturbConfig,
    TrackBatch,
    contacts,
    gate_passes,
    load_track,
    nearest_obstacles_body,
    next_gates_body,
    perturb,
    random_track,
    range_sensor,
)
from quadgym.tasks.base import COMPLETED, FLYING, Task
from quadgym.tasks.config import TaskConfig, check, nonneg
from quadgym.tasks.core import norm3, physics_step, rotation_rows
from quadgym.tasks.observation import ObservationLayout, ObsTerm
from quadgym.tasks.registry import register
from quadgym.tasks.state import TaskState

GATE_ROWS, POLE_ROWS, BOX_ROWS = 9, 4, 7  # packed floats per gate, pole, box
# rows of the "race" field: gate counter, contact kind, min clearance m, max speed m/s
COUNTER, KIND, CLEARANCE, SPEED = range(4)


@dataclass(frozen=True)
class RaceRewardConfig:
    """Weights of the race reward (module docstring)."""

    progress: float = 1.0
    gate: float = 5.0
    collision: float = 10.0
    body_rate: float = 0.01

    def __post_init__(self) -> None:
        nonneg(*((f"race.reward.{k}", v) for k, v in vars(self).items()))


@dataclass(frozen=True)
class RaceConfig:
    """The ``race`` section: track, laps, level, vehicle sphere, observation, reward."""

    track: str = "loop4"
    laps: int = 0  # 0: the track file's laps
    level: int = 0
    vehicle_radius_m: float = 0.4
    next_gates: int = 2
    obstacles: int = 2
    obstacle_range_m: float = 10.0
    range_rays: int = 0
    range_max_m: float = 5.0
    exact_clearance: bool = False  # contacts are exact either way; see geometry.contacts
    max_clearance_m: float = 1.0
    perturbation: PerturbConfig = field(default_factory=PerturbConfig)
    generator: GeneratorConfig = field(default_factory=GeneratorConfig)
    random_pool: int = 64
    random_seed: int = 0
    reward: RaceRewardConfig = field(default_factory=RaceRewardConfig)

    def __post_init__(self) -> None:
        for key, low, high in (
            ("laps", 0, 100),
            ("level", 0, 3),
            ("next_gates", 1, 10),
            ("obstacles", 0, 10),
            ("range_rays", 0, 256),
            ("random_pool", 1, 100000),
        ):
            value = getattr(self, key)
            ok = isinstance(value, int) and not isinstance(value, bool) and low <= value <= high
            check(ok, f"race.{key}", f"an integer in [{low}, {high}]", value)
        for key in ("vehicle_radius_m", "obstacle_range_m", "range_max_m", "max_clearance_m"):
            value = getattr(self, key)
            check(math.isfinite(value) and value > 0, f"race.{key}", "a finite number > 0", value)

    @cached_property
    def nominal_track(self):
        """The track file, validated (ConfigError naming ``race.track`` and the field)."""
        try:
            track = load_track(self.track)
        except ConfigError as exc:
            raise ConfigError(f"race.track = {self.track!r}: {exc}", "race.track") from None
        return dataclasses.replace(track, laps=self.laps) if self.laps else track


@dataclass(frozen=True)
class RaceTaskConfig(TaskConfig):
    """TaskConfig with the ``race`` section."""

    race: RaceConfig = field(default_factory=RaceConfig)

    def __post_init__(self) -> None:
        super().__post_init__()
        self.race.nominal_track  # noqa: B018 - a bad track file fails at load, naming it


# --------------------------------------------------------------------------- packing
def pack_tracks(batch: TrackBatch) -> dict[str, np.ndarray]:
    """A TrackBatch as task fields with the env axis last (``track_gates`` ``(9 G, N)``,
    ``track_poles`` ``(4 P, N)``, ``track_boxes`` ``(7 B, N)``)."""
    n = batch.num_envs
    gates = np.concatenate(
        [
            batch.gate_center_m,
            batch.gate_yaw_rad[..., None],
            batch.gate_pitch_rad[..., None],
            batch.gate_half_opening_m,
            batch.gate_frame_width_m[..., None],
            batch.gate_depth_m[..., None],
        ],
        axis=-1,
    )
    poles = np.concatenate(
        [batch.pole_xy_m, batch.pole_radius_m[..., None], batch.pole_height_m[..., None]], -1
    )
    boxes = np.concatenate([batch.box_center_m, batch.box_half_m, batch.box_yaw_rad[..., None]], -1)
    return {
        "track_gates": gates.reshape(n, -1).T.copy(),
        "track_poles": poles.reshape(n, -1).T.copy(),
        "track_boxes": boxes.reshape(n, -1).T.copy(),
    }


def unpack_tracks(fields: dict, laps: int) -> TrackBatch:
    """Inverse of :func:`pack_tracks`."""
    n = fields["track_gates"].shape[1]
    g = fields["track_gates"].T.reshape(n, -1, GATE_ROWS)
    p = fields["track_poles"].T.reshape(n, -1, POLE_ROWS)
    b = fields["track_boxes"].T.reshape(n, -1, BOX_ROWS)
    return TrackBatch(
        gate_center_m=g[..., 0:3],
        gate_yaw_rad=g[..., 3],
        gate_pitch_rad=g[..., 4],
        gate_half_opening_m=g[..., 5:7],
        gate_frame_width_m=g[..., 7],
        gate_depth_m=g[..., 8],
        pole_xy_m=p[..., 0:2],
        pole_radius_m=p[..., 2],
        pole_height_m=p[..., 3],
        box_center_m=b[..., 0:3],
        box_half_m=b[..., 3:6],
        box_yaw_rad=b[..., 6],
        laps=laps,
    )


def take(batch: TrackBatch, idx) -> TrackBatch:
    """The tracks ``idx`` of a batch (one per new env)."""
    names = [f.name for f in dataclasses.fields(batch) if f.name != "laps"]
    return TrackBatch(**{k: getattr(batch, k)[idx] for k in names}, laps=batch.laps)


def fibonacci_directions(k: int) -> np.ndarray:
    """``k`` unit vectors spread evenly over the sphere (golden-angle spiral), ``(k, 3)``."""
    i = np.arange(k) + 0.5
    z = 1.0 - 2.0 * i / k
    phi = np.pi * (3.0 - np.sqrt(5.0)) * i
    r = np.sqrt(1.0 - z * z)
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)


def rotation_matrices(rot) -> np.ndarray:
    """The 9 row-major entries of R (``rotation_rows``) -> ``(N, 3, 3)`` body-to-world."""
    entries = [np.broadcast_to(np.asarray(r, np.float64), np.shape(rot[8])) for r in rot]
    return np.stack(entries, axis=-1).reshape(-1, 3, 3)


class RaceTask(Task):
    """Race through the gates (module docstring)."""

    name = "race"
    env_id = "quadgym/Race-v0"
    config_class = RaceTaskConfig
    state_fields = ("track_gates", "track_poles", "track_boxes", "start", "race", "lap_end_s")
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
        self.track = rc.nominal_track
        self.laps = self.track.laps
        self.substeps = cfg.physics_substeps
        h = cfg.dt / cfg.physics_substeps
        self.substep_dynamics = QuadrotorDynamics(self.plant, h, 1, cfg.integrator)
        self.collision_code = self.codes["collision"]
        self.rays = fibonacci_directions(rc.range_rays) if rc.range_rays else None
        randomized = self.randomization is not None
        self.perturbs = rc.level >= 2 and randomized
        if rc.level == 3:
            gen = dataclasses.replace(rc.generator, laps=self.laps)
            rng = np.random.default_rng(rc.random_seed)
            tracks = [random_track(rng, gen) for _ in range(rc.random_pool)]
        else:
            tracks = [self.track]
        self.pool = TrackBatch.stack(tracks)
        self.pool_starts = np.array([[*t.start.position_m, t.start.yaw_rad] for t in tracks])
        self.total_gates = self.pool.num_gates * self.laps
        self.per_env = self.perturbs or rc.level == 3  # envs fly tracks of their own
        self._cache: tuple = ()
        self._shared: TrackBatch | None = None

    @staticmethod
    def make_layout(cfg: TaskConfig, params) -> ObservationLayout:
        """The usual terms plus ``gates``, ``obstacles`` and (K > 0) ``rays``."""
        rc = cfg.race
        base = ObservationLayout.from_config(cfg, params)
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
        """Each env's track (level 3: drawn from the pool; level 2: perturbed), its start."""
        idx = rng.integers(self.pool.num_envs, size=n) if self.race.level == 3 else np.zeros(n, int)
        batch = take(self.pool, idx)
        if self.perturbs:
            batch = perturb(batch, rng, self.race.perturbation)
        stats = np.zeros((4, n))
        stats[CLEARANCE] = self.race.max_clearance_m
        return pack_tracks(batch) | {
            "start": self.pool_starts[idx].T.copy(),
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
        return start[None, :3].copy(), x

    def tracks(self, fields: dict) -> TrackBatch:
        """The envs' TrackBatch: one shared batch per N without per-env tracks, else
        rebuilt from the task fields when a reset replaced them (memos, not state)."""
        n = fields["track_gates"].shape[1]
        if not self.per_env:  # levels 0-1: one track for all, its derived arrays kept
            if self._shared is None or self._shared.num_envs < n:
                self._shared = take(self.pool, np.zeros(n, dtype=np.int64))
            return self._shared.head(n)  # views: a reset's k new envs cost nothing
        key = (id(fields["track_gates"]), id(fields["track_poles"]), id(fields["track_boxes"]))
        for memo_key, batch in self._cache:
            if memo_key == key:
                return batch
        batch = unpack_tracks(fields, self.laps)
        self._cache = ((key, batch), *self._cache[:1])  # the envs' and a reset's new ones
        return batch

    # ------------------------------------------------------------ physics and events
    def _actuate(self, s: TaskState, a):
        """The substeps one by one (the fleet's loop); gates and contacts on their stack."""
        applied, queue = a, s.action_queue
        if self.action_latency is not None:
            applied, queue = self.action_latency.apply(s, a)
        x, integral, nonfinite = s.x, s.rate_integral, None
        cmd = None if self.inner_loop else self.actions.command(applied)
        path = np.empty((self.substeps + 1, x.shape[1], 3))
        path[0] = x[S.POSITION].T
        for i in range(self.substeps):
            if self.inner_loop:
                cmd, integral = self.actions.substep_command(applied, x, integral)
            x, bad = physics_step(self.substep_dynamics, x, cmd, s.disturbance, s.coeffs)
            if bad is not None:
                nonfinite = bad if nonfinite is None else nonfinite | bad
            path[i + 1] = x[S.POSITION].T
        return x, nonfinite, integral, queue, self._events(s, path)

    def _events(self, s: TaskState, path: np.ndarray) -> dict:
        """Gate counter, first contact, clearance and lap ends after a step's ``path``."""
        f = s.task_fields
        batch, rc = self.tracks(f), self.race
        stats = f["race"].copy()
        before = stats[COUNTER].astype(np.int64)
        passes = gate_passes(batch, before, path, radius_m=rc.vehicle_radius_m)
        hit = contacts(
            batch,
            path,
            radius_m=rc.vehicle_radius_m,
            max_clearance_m=rc.max_clearance_m,
            exact_clearance=rc.exact_clearance,
        )
        after = np.minimum(passes.next_gate, self.total_gates)
        stats[COUNTER] = after
        stats[KIND] = hit.kind
        stats[CLEARANCE] = np.minimum(stats[CLEARANCE], hit.clearance_m)
        lap_end = f["lap_end_s"]
        g = batch.num_gates
        new_lap = (after // g > before // g) & (after > before)
        if new_lap.any():
            lap_end = lap_end.copy()
            h = self.dt / self.substeps
            t = s.steps * self.dt + (passes.substep + 1) * h
            rows = np.nonzero(new_lap)[0]
            lap_end[after[rows] // g - 1, rows] = t[rows]
        return {"race": stats, "lap_end_s": lap_end}

    def _advance(self, s: TaskState, a, rng):
        nxt, rot, vel = super()._advance(s, a, rng)
        stats = nxt.task_fields["race"]
        stats[SPEED] = np.maximum(stats[SPEED], norm3(vel))  # a fresh copy (_events)
        return nxt, rot, vel

    # ------------------------------------------------------------ ends, reward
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
        rows = np.arange(s.num_envs)
        centre = batch.gate_center_m[rows, before % batch.num_gates].T
        d_prev = norm3(s.x[S.POSITION] - centre)
        d_now = norm3(nxt.x[S.POSITION] - centre)
        passed = nxt.task_fields["race"][COUNTER] - before
        rate = norm3(nxt.x[S.BODY_RATES])
        return (
            w.progress * (d_prev - d_now)
            + w.gate * passed
            - w.body_rate * rate
            - w.collision * self.crashed(code)
        )

    def _reference_inputs(self, s: TaskState, vel):
        """The ``gates``, ``obstacles`` and ``rays`` rows (module docstring)."""
        x, rc = s.x, self.race
        batch = self.tracks(s.task_fields)
        pos = x[S.POSITION].T
        rot = rotation_matrices(rotation_rows(x[S.PHI], x[S.THETA], x[S.PSI]))
        gate = s.task_fields["race"][COUNTER].astype(np.int64)
        centre, normal = next_gates_body(batch, gate, pos, rot, rc.next_gates)
        own = {"gates": np.concatenate([centre, normal], axis=-1).reshape(s.num_envs, -1).T}
        if rc.obstacles:
            vec, dist = nearest_obstacles_body(batch, pos, rot, rc.obstacles, rc.obstacle_range_m)
            rows = np.concatenate([vec, dist[..., None]], axis=-1)
            own["obstacles"] = rows.reshape(s.num_envs, -1).T
        if self.rays is not None:
            own["rays"] = range_sensor(batch, pos, rot, self.rays, rc.range_max_m).T
        return vel, {"own": own}

    def success(self, state, code, terminated):
        """Every gate of every lap passed without a contact."""
        return code == COMPLETED

    # ------------------------------------------------------------ info and metrics
    def episode_info(self, state: TaskState, done: np.ndarray) -> dict:
        """Gates passed, laps, mean lap time over the completed laps, the race time,
        min clearance, max speed."""
        stats, ends = state.task_fields["race"], state.task_fields["lap_end_s"]
        laps = np.isfinite(ends).sum(axis=0)
        last = np.where(laps > 0, ends[np.maximum(laps - 1, 0), np.arange(state.num_envs)], np.nan)
        with np.errstate(invalid="ignore", divide="ignore"):
            lap_time = np.where(laps > 0, last / np.maximum(laps, 1), np.nan)
        race = np.where(stats[COUNTER] >= self.total_gates, last, np.nan)
        return {
            "gates_passed": stats[COUNTER],
            "laps_completed": laps.astype(np.float64),
            "lap_time_s": lap_time,
            "race_time_s": race,
            "min_clearance_m": stats[CLEARANCE],
            "max_speed_m_s": stats[SPEED],
        }

    def info(self, state: TaskState, code=None, done=None) -> dict:
        """The end-of-episode info plus ``collision_kind`` (a name of geometry.KINDS)."""
        out = super().info(state, code, done)
        done = out["_reason"]
        kind = np.asarray(KINDS, dtype=object)[state.task_fields["race"][KIND].astype(np.int64)]
        out["collision_kind"] = np.where(done, kind, "")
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
        """Completion, lap time, gates, clearance, max speed, collisions by kind."""
        end = getattr(traj, "end_info", {}) or {}
        n = traj.length.shape[0]

        def get(key):
            return np.asarray(end.get(key, np.full(n, np.nan)), dtype=np.float64)

        kind = np.asarray(end.get("collision_kind", np.full(n, "")), dtype=object)
        out = {
            "completion": (traj.reason == "completed").astype(np.float64),
            "lap_time_s": np.where(traj.reason == "completed", get("lap_time_s"), np.nan),
            "race_time_s": get("race_time_s"),
            "gates_passed": get("gates_passed"),
            "min_clearance_m": get("min_clearance_m"),
            "max_speed_m_s": get("max_speed_m_s"),
        }
        for name in KINDS[1:]:
            out[f"collision_{name}"] = (kind == name).astype(np.float64)
        return out


register(RaceTask)
