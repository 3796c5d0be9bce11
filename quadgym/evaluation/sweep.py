"""Parameter sweeps and vehicle overrides for evaluation (``--sweep``, ``--set vehicle.*``).

``PARAM=v1,v2,...`` - one parameter, a list of values (each parsed as a YAML scalar):

* scale form - ``mass``, ``inertia`` (all three), ``k_f``, ``k_m``, ``tau_motor``,
  ``motor_gain``: the value multiplies the nominal vehicle's value (``mass=0.7,1.0,1.3``).
* vehicle field - ``vehicle.mass_kg=2.0,2.677,3.4`` or the bare field name (``mass_kg=...``):
  absolute values of a :class:`~quadgym.dynamics.QuadrotorParams` field.
* anything else - a dotted TaskConfig key, e.g. ``wind.mean_speed_m_s=0,2,4`` or
  ``init.position_m=0.5,1,2``; sweeping a ``wind.*`` key turns the wind on unless
  ``wind.enabled`` is set explicitly.

Vehicle changes alter the simulated plant only: the env keeps its nominal interface and the
LQR keeps its nominal design (see :mod:`quadgym.evaluation.rollout`).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import yaml

from quadgym.config import ConfigError, from_dict, to_dict
from quadgym.dynamics import QuadrotorParams

SCALE_GROUPS: dict[str, tuple[str, ...]] = {
    "mass": ("mass_kg",),
    "inertia": ("ixx_kg_m2", "iyy_kg_m2", "izz_kg_m2"),
    "k_f": ("k_f_N_s2",),
    "k_m": ("k_m_Nm_s2",),
    "tau_motor": ("tau_motor_s",),
    "motor_gain": ("motor_gain",),
}
VEHICLE_FIELDS = tuple(f.name for f in dataclasses.fields(QuadrotorParams))


@dataclass(frozen=True)
class Sweep:
    """A parsed ``--sweep``: ``kind`` is ``"scale"``, ``"vehicle"`` or ``"task"``."""

    param: str
    kind: str
    key: str  # vehicle field / scale group / dotted task key
    values: tuple[Any, ...]

    def changes(self, value) -> tuple[dict[str, Any], dict[str, Any]]:
        """``(task_overrides, vehicle_changes)`` for one value; vehicle changes are
        ``{field: ("scale", v) | ("abs", v)}``."""
        if self.kind == "scale":
            return {}, {f: ("scale", value) for f in SCALE_GROUPS[self.key]}
        if self.kind == "vehicle":
            return {}, {self.key: ("abs", value)}
        out: dict[str, Any] = {}
        node = out
        *parents, leaf = self.key.split(".")
        for part in parents:
            node = node.setdefault(part, {})
        node[leaf] = value
        return out, {}

    def label(self, value) -> str:
        """``param=value`` (used for output subdirectories and table rows)."""
        return f"{self.param}={value:g}" if isinstance(value, float) else f"{self.param}={value}"


def _number(value, param: str):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ConfigError(f"{param}: values must be finite numbers, got {value!r}")
    return value


def parse_sweep(spec: str) -> Sweep:
    """Parse ``PARAM=v1,v2,...`` (module docstring); ConfigError on bad syntax."""
    if not isinstance(spec, str) or "=" not in spec:
        raise ConfigError(f"expected PARAM=v1,v2,..., got {spec!r}")
    param, raw = (s.strip() for s in spec.split("=", 1))
    if not param or any(not part for part in param.split(".")):
        raise ConfigError(f"empty parameter name in {spec!r}")
    items = [s.strip() for s in raw.split(",")]
    if not raw.strip() or any(not s for s in items):
        raise ConfigError(f"{param}: expected a comma-separated list of values, got {raw!r}")
    try:
        values = [yaml.safe_load(s) for s in items]
    except yaml.YAMLError as exc:
        raise ConfigError(f"{param}: cannot parse values {raw!r}: {exc}") from exc
    if len(set(map(repr, values))) != len(values):
        raise ConfigError(f"{param}: values repeat in {raw!r}")
    if param in SCALE_GROUPS:
        values = [_number(v, param) for v in values]
        if any(v <= 0 for v in values):
            raise ConfigError(f"{param}: scale factors must be > 0, got {values}")
        return Sweep(param, "scale", param, tuple(values))
    field = param.removeprefix("vehicle.") if param.startswith("vehicle.") else param
    if field in VEHICLE_FIELDS:
        return Sweep(param, "vehicle", field, tuple(values))
    if param.startswith("vehicle."):
        raise ConfigError(
            f"unknown vehicle field {field!r}; allowed: {list(VEHICLE_FIELDS)} "
            f"or a scale form {list(SCALE_GROUPS)}"
        )
    return Sweep(param, "task", param, tuple(values))


def split_vehicle_overrides(overrides: dict[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """Split ``parse_overrides`` output: ``vehicle: {field: v}`` becomes absolute vehicle
    changes; ``vehicle: name`` (a vehicle file) stays a task override."""
    task = dict(overrides)
    vehicle = task.get("vehicle")
    if isinstance(vehicle, dict):
        del task["vehicle"]
        unknown = sorted(set(vehicle) - set(VEHICLE_FIELDS))
        if unknown:
            raise ConfigError(
                f"unknown config key 'vehicle.{unknown[0]}'; allowed keys: {list(VEHICLE_FIELDS)}"
            )
        return task, {k: ("abs", v) for k, v in vehicle.items()}
    return task, {}


def apply_vehicle_changes(nominal: QuadrotorParams, changes: dict[str, Any]) -> QuadrotorParams:
    """Nominal vehicle with ``{field: ("scale"|"abs", v)}`` applied, validated."""
    data = to_dict(nominal)
    for name, (mode, value) in changes.items():
        data[name] = data[name] * value if mode == "scale" else value
    return from_dict(QuadrotorParams, data, prefix="vehicle")
