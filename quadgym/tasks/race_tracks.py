"""The tracks a race's envs fly, kept as task fields, and the batches the checks read.

Each env's gates, poles and boxes are task fields with the env axis last
(:func:`pack_tracks`), so level 2 (perturbed per episode) and level 3 (a random track per
episode) give every env its own track and a reset replaces it with the rest of the state.
:class:`RaceTracks` draws them (:meth:`RaceTracks.initial_fields`) and turns the fields back
into the :class:`~quadgym.geometry.TrackBatch` of the geometry checks
(:meth:`RaceTracks.batch`): at levels 0-1 every env flies the one nominal track, so a single
batch, built once for the largest N seen, serves every call (a reset's new envs get
:meth:`~quadgym.geometry.TrackBatch.head` views of it, derived arrays included).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from quadgym.geometry import (
    TrackBatch,
    clearance_grid,
    contacts,
    perturb,
    perturbation_slack,
    random_track,
)
from quadgym.geometry.collisions import NONE
from quadgym.tasks.race_config import RaceConfig

GATE_ROWS, POLE_ROWS, BOX_ROWS = 9, 4, 7  # packed floats per gate, pole, box
TRACK_FIELDS = ("track_gates", "track_poles", "track_boxes")
LEG_START_CLEARANCE_M = 0.3  # a leg start's vehicle sphere keeps this far from every solid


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


def leg_starts(
    batch: TrackBatch,
    rng: np.random.Generator,
    start: np.ndarray,
    fraction: float,
    laps: int,
    radius_m: float,
    max_speed_m_s: float = 0.0,
    path: str = "line",
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Training starts on the legs of the envs' tracks (``race.random_start``).

    Each env, with probability ``fraction``, starts at a uniform parameter (10-90 %) of a
    random leg, the path to gate k's centre from gate k-1's (from the track start for the
    first gate of the first lap), its gate counter at that gate (any lap), flying along the
    path at a uniform speed in ``[0, max_speed_m_s]`` (``race.random_start_speed_m_s``),
    heading along it. ``path`` (``race.random_start_path``): ``line``, the straight line
    (heading and velocity towards gate k's centre); ``curve``, the cubic Hermite curve that
    leaves gate k-1 along its normal (the start along its heading) and enters gate k along
    its normal, both tangents as long as the chord (:func:`hermite_legs`): where a racing
    line runs, so a start near a gate faces through it. The rest, and every leg point whose
    sphere of ``radius_m`` comes within ``LEG_START_CLEARANCE_M`` of a solid or the ground,
    start at rest at their track start ``start`` ``(4, N)`` (NED m, yaw rad). Returns the
    starts ``(4, N)``, the gate counters ``(N,)`` and the start velocities ``(3, N)`` (world
    NED, m/s; zero off the legs).
    """
    n, g = batch.num_envs, batch.num_gates
    counter = rng.integers(g * laps, size=n)
    leg = rng.random(n) < fraction
    u = rng.uniform(0.1, 0.9, size=n)
    rows = np.arange(n)
    first = counter == 0
    centre = batch.gate_center_m[rows, counter % g]
    prev = np.where(first[:, None], start[:3].T, batch.gate_center_m[rows, (counter - 1) % g])
    if path == "curve":
        normals = batch.gate_rotation[..., :, 0]  # (N, G, 3): the pass direction
        heading = np.stack([np.cos(start[3]), np.sin(start[3]), np.zeros(n)], axis=1)
        leave = np.where(first[:, None], heading, normals[rows, (counter - 1) % g])
        point, ahead = hermite_legs(prev, leave, centre, normals[rows, counter % g], u)
    else:
        point = prev + u[:, None] * (centre - prev)
        ahead = centre - point
    pose = np.concatenate([point, np.arctan2(ahead[:, 1], ahead[:, 0])[:, None]], axis=1).T
    near = radius_m + LEG_START_CLEARANCE_M
    hit = contacts(batch, np.stack([point, point]), radius_m=near, exact_clearance=False)
    leg &= hit.kind == NONE
    speed = rng.uniform(0.0, max_speed_m_s, size=n) if max_speed_m_s > 0 else np.zeros(n)
    unit = ahead / np.maximum(np.linalg.norm(ahead, axis=1, keepdims=True), 1e-12)
    velocity = np.where(leg, (speed[:, None] * unit).T, 0.0)
    return np.where(leg, pose, start), np.where(leg, counter, 0), velocity


def hermite_legs(p0, n0, p1, n1, u) -> tuple[np.ndarray, np.ndarray]:
    """Points and tangents ``(N, 3)`` at parameters ``u`` ``(N,)`` of the cubic Hermite
    curves from ``p0`` along the unit direction ``n0`` to ``p1`` along ``n1`` (``(N, 3)``),
    each tangent scaled to the chord's length."""
    chord = np.linalg.norm(p1 - p0, axis=1, keepdims=True)
    t0, t1, s = chord * n0, chord * n1, u[:, None]
    s2, s3 = s * s, s * s * s
    point = (2 * s3 - 3 * s2 + 1) * p0 + (s3 - 2 * s2 + s) * t0 + (3 * s2 - 2 * s3) * p1
    point = point + (s3 - s2) * t1
    tangent = (6 * s2 - 6 * s) * p0 + (3 * s2 - 4 * s + 1) * t0 + (6 * s - 6 * s2) * p1
    return point, tangent + (3 * s2 - 2 * s) * t1


def take(batch: TrackBatch, idx) -> TrackBatch:
    """The tracks ``idx`` of a batch (one per new env)."""
    names = [f.name for f in dataclasses.fields(batch) if f.name != "laps"]
    return TrackBatch(**{k: getattr(batch, k)[idx] for k in names}, laps=batch.laps)


class RaceTracks:
    """The pool of tracks of a race config, each env's draw, and the batches of the fields.

    Level 3 draws from ``random_pool`` tracks generated from ``random_seed``; the other
    levels from the nominal track, which level 2 perturbs per episode while ``perturbs``
    (the randomization section is on; :mod:`quadgym.tasks.race` docstring).
    """

    def __init__(self, rc: RaceConfig, perturbs: bool) -> None:
        self.race, self.perturbs = rc, perturbs
        self.track = rc.nominal_track
        self.laps = self.track.laps
        if rc.level == 3:
            gen = dataclasses.replace(rc.generator, laps=self.laps)
            rng = np.random.default_rng(rc.random_seed)
            tracks = [random_track(rng, gen) for _ in range(rc.random_pool)]
        else:
            tracks = [self.track]
        self.tracks = tuple(tracks)  # the pool's nominal tracks, by index
        self.pool = TrackBatch.stack(tracks)
        self.pool_starts = np.array([[*t.start.position_m, t.start.yaw_rad] for t in tracks])
        self.per_env = perturbs or rc.level == 3  # envs fly tracks of their own
        self.grid = None  # level 3: the envs' tracks have no common grid
        if rc.level < 3:  # the nominal track's, loosened by how far level 2 moves a solid
            pc = rc.perturbation
            slack = perturbation_slack(
                self.pool, pc.gate_position_m, pc.gate_yaw_rad, pc.obstacle_position_m
            )
            self.grid = clearance_grid(self.track).with_slack(slack if perturbs else 0.0)
        self._nominal = pack_tracks(self.pool)  # one column: the track of levels 0-1
        self._memo: tuple = ()
        self._shared: TrackBatch | None = None

    def initial_fields(self, rng: np.random.Generator, n: int) -> tuple[dict, np.ndarray]:
        """The track fields of ``n`` new episodes and each one's pool index."""
        if not self.per_env:
            idx = np.zeros(n, dtype=np.int64)
            return {k: np.repeat(v, n, axis=1) for k, v in self._nominal.items()}, idx
        idx = rng.integers(self.pool.num_envs, size=n) if self.race.level == 3 else np.zeros(n, int)
        batch = take(self.pool, idx)
        if self.perturbs:
            batch = perturb(batch, rng, self.race.perturbation)
        return pack_tracks(batch), idx

    def batch(self, fields: dict) -> TrackBatch:
        """The envs' TrackBatch (memos, not state): the shared one at levels 0-1, else
        rebuilt from the fields when a reset replaced them (the last two kept: the envs'
        and a reset's new ones)."""
        n = fields["track_gates"].shape[1]
        if not self.per_env:
            if self._shared is None or self._shared.num_envs < n:
                self._shared = take(self.pool, np.zeros(n, dtype=np.int64))
            return self._shared.head(n)
        arrays = tuple(fields[k] for k in TRACK_FIELDS)  # held: their ids stay theirs
        for held, batch in self._memo:
            if all(a is b for a, b in zip(held, arrays)):
                return batch
        batch = unpack_tracks(fields, self.laps)
        self._memo = ((arrays, batch), *self._memo[:1])
        return batch
