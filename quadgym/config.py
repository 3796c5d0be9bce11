"""YAML <-> frozen dataclasses, with dotted ``key=value`` overrides.

Every config object in quadgym is a frozen dataclass whose field names are the YAML keys.
:func:`from_dict` builds one from a mapping and fails on the first unknown key or badly typed
value with a :class:`ConfigError` that names the dotted key and what is allowed.
"""

from __future__ import annotations

import dataclasses
import math
import os
import re
import tempfile
import types
import typing
import warnings
from collections.abc import Mapping
from pathlib import Path
from typing import Any, TypeVar

import yaml

T = TypeVar("T")

_EXPONENT_NUMBER = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)[eE][-+]?\d+")

CONFIG_DIR = Path(__file__).resolve().parent / "configs"


class ConfigError(ValueError):
    """A config key is unknown or its value is not allowed.

    ``key`` (when known) is the dotted key the message names; :meth:`under` puts it under a
    section (``reward.x`` -> ``env.reward.x``) without parsing the message.
    """

    def __init__(self, message: str, key: str | None = None) -> None:
        super().__init__(message)
        if key is not None and key not in message:
            raise AssertionError(f"ConfigError key {key!r} is not in its message {message!r}")
        self.key = key

    def under(self, section: str) -> ConfigError:
        """The same error with its key (or, without a key, the message) under ``section``."""
        message = str(self)
        if self.key is None:
            return ConfigError(f"{section}: {message}")
        at = message.index(self.key)
        key = f"{section}.{self.key}"
        return ConfigError(message[:at] + key + message[at + len(self.key) :], key)


def check(ok: bool, key: str, allowed: str, value: Any) -> None:
    """Raise ``ConfigError("KEY must be ALLOWED, got VALUE")`` unless ``ok``.

    The one validation helper of every config dataclass (``__post_init__``), e.g.
    ``check(math.isfinite(x) and x > 0, "track.radius_m", "a finite number > 0", x)``.
    """
    if not ok:
        raise ConfigError(f"{key} must be {allowed}, got {value!r}", key)


def is_number(value: Any) -> bool:
    """True for a finite int or float (not a bool)."""
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def check_number(
    key: str,
    value: Any,
    *,
    gt: float | None = None,
    ge: float | None = None,
    lt: float | None = None,
    le: float | None = None,
) -> None:
    """``value`` is a finite number within the given bounds (``gt=0``: ``> 0``), else
    ConfigError naming ``key`` and the bounds."""
    bounds = [(">", gt), (">=", ge), ("<", lt), ("<=", le)]
    allowed = " and ".join(f"{op} {b:g}" for op, b in bounds if b is not None)
    ok = is_number(value) and all(
        b is None or {">": value > b, ">=": value >= b, "<": value < b, "<=": value <= b}[op]
        for op, b in bounds
    )
    check(ok, key, f"a finite number {allowed}".rstrip(), value)


def check_writable(path: str | os.PathLike, what: str = "directory") -> Path:
    """Raise ConfigError unless ``path`` (or its nearest existing ancestor) takes new files.

    Nothing is created: a temp file is made and removed in the nearest existing directory
    (permission bits do not bind root, a read-only or full file system does).
    """
    path = Path(path)
    probe = path
    while not probe.exists() and probe.parent != probe:
        probe = probe.parent
    if probe.exists() and not probe.is_dir():
        raise ConfigError(f"{what} {path}: {probe} is a file, not a directory")
    try:
        fd, tmp = tempfile.mkstemp(prefix=".quadgym-probe-", dir=probe)
        os.close(fd)
        os.unlink(tmp)
    except OSError as exc:
        raise ConfigError(f"{what} {path} is not writable ({probe}: {exc.strerror})") from None
    return path


def is_config_path(name: str | os.PathLike) -> bool:
    """True if ``name`` is a path (has a separator or a ``.yaml``/``.yml`` suffix), not a name."""
    text = os.fspath(name)
    seps = {os.sep, "/"} | ({os.altsep} if os.altsep else set())
    return any(sep in text for sep in seps) or Path(text).suffix in (".yaml", ".yml")


def resolve_config_path(name: str | os.PathLike, subdir: str = "") -> Path:
    """Find a YAML file: a path must exist; a bare name is a packaged file in ``configs/``.

    A path (anything with a separator or a ``.yaml``/``.yml`` suffix) never falls back to the
    packaged file of the same name: ``/nope/waypoint_ppo.yaml`` is an error, not waypoint.
    """
    text = os.fspath(name)
    if not text:
        raise ConfigError("config name is empty")
    if is_config_path(text):
        path = Path(text)
        if path.is_file():
            return path
        what = "is a directory, not a YAML file" if path.is_dir() else "does not exist"
        raise ConfigError(f"config file {text!r} {what}")
    for candidate in (CONFIG_DIR / subdir / f"{text}.yaml", CONFIG_DIR / f"{text}.yaml"):
        if candidate.is_file():
            return candidate
    where = CONFIG_DIR / subdir
    names = sorted(p.stem for p in where.glob("*.yaml")) if where.is_dir() else []
    raise ConfigError(
        f"no packaged config named {text!r} in {where}"
        + (f"; choose one of {names}" if names else "")
        + " (a file path needs a separator or a .yaml suffix)"
    )


class _UniqueKeyLoader(yaml.SafeLoader):
    """SafeLoader that rejects a mapping with the same key twice (last-wins hides typos)."""


def _construct_unique_mapping(loader: yaml.SafeLoader, node: yaml.MappingNode, deep=False):
    loader.flatten_mapping(node)
    seen: dict[Any, yaml.Mark] = {}
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=deep)
        if key in seen:
            raise ConfigError(
                f"duplicate key {key!r} at line {key_node.start_mark.line + 1} "
                f"(first at line {seen[key].line + 1})"
            )
        seen[key] = key_node.start_mark
    return loader.construct_mapping(node, deep=deep)


_UniqueKeyLoader.add_constructor(
    yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_unique_mapping
)


def parse_yaml(text: str, source: str = "<string>") -> Any:
    """YAML text -> Python objects; syntax errors and duplicate keys raise ConfigError."""
    try:
        return yaml.load(text, Loader=_UniqueKeyLoader)  # a SafeLoader subclass
    except ConfigError as exc:
        raise ConfigError(f"{source}: {exc}") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" (line {mark.line + 1}, column {mark.column + 1})" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ConfigError(f"{source}: invalid YAML{where}: {problem}") from None


def load_yaml(path: str | os.PathLike) -> dict[str, Any]:
    """Read a YAML mapping; an empty file is an empty mapping (with a warning).

    Unreadable files, invalid UTF-8, YAML syntax errors and duplicate keys raise ConfigError
    naming the file.
    """
    try:
        raw = Path(path).read_bytes()
    except OSError as exc:
        raise ConfigError(f"cannot read config file {str(path)!r}: {exc.strerror}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(
            f"{path}: not UTF-8 text (byte {raw[exc.start]:#04x} at offset {exc.start})"
        ) from None
    data = parse_yaml(text, str(path))
    if data is None:
        warnings.warn(f"{path} is empty: only the defaults are used", stacklevel=2)
        return {}
    if not isinstance(data, Mapping):
        raise ConfigError(f"{path}: top level must be a mapping, got {type(data).__name__}")
    return dict(data)


def _convert(value: Any, tp: Any, key: str) -> Any:
    """Convert one YAML value to the annotated type, or raise naming ``key``."""
    origin = typing.get_origin(tp)
    if tp is Any:
        return value
    if origin in (typing.Union, types.UnionType):
        args = typing.get_args(tp)
        if value is None and type(None) in args:
            return None
        errors = []
        for arg in args:
            if arg is type(None):
                continue
            try:
                return _convert(value, arg, key)
            except ConfigError as exc:
                errors.append(str(exc))
        raise ConfigError(
            errors[0]
            if len(errors) == 1
            else f"{key}: {value!r} fits none of: "
            + "; ".join(e.removeprefix(f"{key}: ") for e in errors),
            key,
        )
    if origin is typing.Literal:
        allowed = typing.get_args(tp)
        if value not in allowed:
            raise ConfigError(
                f"{key}: {value!r} is not allowed; choose one of {list(allowed)}", key
            )
        return value
    if dataclasses.is_dataclass(tp):
        if isinstance(value, tp):
            return value
        if not isinstance(value, Mapping):
            raise ConfigError(f"{key}: expected a mapping, got {value!r}", key)
        return from_dict(tp, value, prefix=key)
    if origin in (tuple, list):
        if isinstance(value, str) or not isinstance(value, typing.Sequence):
            raise ConfigError(f"{key}: expected a list, got {value!r}", key)
        args = typing.get_args(tp)
        if origin is tuple and args and args[-1] is not Ellipsis:
            if len(value) != len(args):
                raise ConfigError(f"{key}: expected {len(args)} values, got {len(value)}", key)
            items = [_convert(v, a, f"{key}[{i}]") for i, (v, a) in enumerate(zip(value, args))]
        else:
            inner = args[0] if args else Any
            items = [_convert(v, inner, f"{key}[{i}]") for i, v in enumerate(value)]
        return tuple(items) if origin is tuple else items
    if origin is dict:
        if not isinstance(value, Mapping):
            raise ConfigError(f"{key}: expected a mapping, got {value!r}", key)
        return dict(value)
    return _convert_scalar(value, tp, key)


def _convert_scalar(value: Any, tp: Any, key: str) -> Any:
    """bool/int/float (finite)/str values; other types pass through."""
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{key}: expected true or false, got {value!r}", key)
        return value
    if tp is int:
        if isinstance(value, str) and _EXPONENT_NUMBER.fullmatch(value.strip()):
            value = float(value)  # 2e6 (a string to PyYAML), as on the command line
        if isinstance(value, bool) or not isinstance(value, int):
            if isinstance(value, float) and value.is_integer():
                return int(value)
            raise ConfigError(f"{key}: expected an integer, got {value!r}", key)
        return value
    if tp is float:
        if isinstance(value, str) and _EXPONENT_NUMBER.fullmatch(value.strip()):
            # PyYAML (YAML 1.1) reads 1e-5, with no dot, as a string; YAML 1.2 calls it a float.
            value = float(value)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{key}: expected a number, got {value!r}", key)
        try:
            value = float(value)
        except OverflowError:
            value = math.inf
        if not math.isfinite(value):
            raise ConfigError(f"{key}: expected a finite number, got {value!r}", key)
        return value
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{key}: expected a string, got {value!r}", key)
        return value
    return value


def from_dict(cls: type[T], data: Mapping[str, Any], prefix: str = "") -> T:
    """Build dataclass ``cls`` from ``data``; unknown keys and bad values raise ConfigError."""
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    kwargs = {}
    for key, value in data.items():
        dotted = f"{prefix}.{key}" if prefix else str(key)
        if key not in fields:
            raise ConfigError(
                f"unknown config key {dotted!r}; allowed keys: {sorted(fields)}", dotted
            )
        kwargs[key] = _convert(value, hints[key], dotted)
    try:
        return cls(**kwargs)
    except ConfigError:
        raise
    except ValueError as exc:
        raise ConfigError(f"{prefix + ': ' if prefix else ''}{exc}") from exc


def to_dict(obj: Any) -> Any:
    """Dataclass (nested) -> plain YAML-friendly dict."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: to_dict(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, (list, tuple)):
        return [to_dict(v) for v in obj]
    if isinstance(obj, dict):
        return {k: to_dict(v) for k, v in obj.items()}
    return obj


def parse_overrides(pairs: typing.Iterable[str]) -> dict[str, Any]:
    """``["a.b=1", "c=[1, 2]"]`` -> nested dict; values are parsed as YAML scalars/lists."""
    out: dict[str, Any] = {}
    for pair in pairs:
        if "=" not in pair:
            raise ConfigError(f"override {pair!r} must look like key=value")
        key, raw = pair.split("=", 1)
        parts = key.strip().split(".")
        if not all(parts):
            raise ConfigError(f"override {pair!r} has an empty key")
        node = out
        for part in parts[:-1]:
            node = node.setdefault(part, {})
            if not isinstance(node, dict):
                raise ConfigError(f"override {pair!r} conflicts with an earlier override")
        node[parts[-1]] = parse_yaml(raw, f"override {pair!r}")
    return out


def deep_merge(base: Mapping[str, Any], update: Mapping[str, Any]) -> dict[str, Any]:
    """Recursively merge ``update`` into a copy of ``base``."""
    out = dict(base)
    for key, value in update.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = deep_merge(out[key], value)
        else:
            out[key] = value
    return out


def nested(dotted: Mapping[str, Any]) -> dict[str, Any]:
    """``{"a.b": 1}`` -> ``{"a": {"b": 1}}`` (through :func:`parse_overrides`' merge rules)."""
    out: dict[str, Any] = {}
    for key, value in dotted.items():
        node: dict[str, Any] = {}
        cur = node
        parts = str(key).split(".")
        for part in parts[:-1]:
            cur = cur.setdefault(part, {})
        cur[parts[-1]] = value
        out = deep_merge(out, node)
    return out


def dump_yaml(obj: Any) -> str:
    """Dataclass or dict -> YAML text (key order kept)."""
    return yaml.safe_dump(to_dict(obj), sort_keys=False)
