"""quadgym.config: dataclass loading errors name the key; atomic writes leave no partial file."""

from __future__ import annotations

import os
import stat

import pytest

from quadgym.config import ConfigError, atomic_write_bytes, atomic_write_text, parse_overrides
from quadgym.envs import load_task_config


def test_unknown_nested_key_is_named_with_its_path():
    with pytest.raises(ConfigError, match=r"reward\.positon"):
        load_task_config("hover", reward={"positon": 1.0})


def test_bad_value_names_key_and_allowed_values():
    with pytest.raises(ConfigError, match=r"observation\.attitude.*rotation_matrix"):
        load_task_config("hover", observation={"attitude": "axis_angle"})
    with pytest.raises(ConfigError, match=r"control_hz: expected a number"):
        load_task_config("hover", control_hz="fast")


def test_overrides_parse_dotted_keys_as_yaml():
    assert parse_overrides(["a.b=1", "a.c=[1, 2]", "d=x"]) == {"a": {"b": 1, "c": [1, 2]}, "d": "x"}
    with pytest.raises(ConfigError, match="key=value"):
        parse_overrides(["novalue"])


def test_atomic_write_replaces_whole_file_with_normal_mode(tmp_path):
    path = tmp_path / "sub" / "out.txt"
    atomic_write_text(path, "first")
    atomic_write_text(path, "second")
    assert path.read_text() == "second"
    mask = os.umask(0)
    os.umask(mask)
    assert stat.S_IMODE(path.stat().st_mode) == 0o666 & ~mask
    assert sorted(p.name for p in path.parent.iterdir()) == ["out.txt"]


def test_failed_atomic_write_keeps_old_file_and_leaves_no_temp(tmp_path):
    path = tmp_path / "out.bin"
    atomic_write_bytes(path, b"old")
    with pytest.raises(TypeError):
        atomic_write_bytes(path, "not bytes")  # type: ignore[arg-type]
    assert path.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["out.bin"]


def test_exponent_without_dot_is_a_number_but_words_are_not(tmp_path):
    """PyYAML reads ``1e-5`` as a string; a float field still takes it, but no other string."""
    from quadgym.config import from_dict, load_yaml
    from quadgym.dynamics import QuadrotorParams

    path = tmp_path / "v.yaml"
    path.write_text("j_r_kg_m2: 1e-5\nmass_kg: 2.5\n")
    params = from_dict(QuadrotorParams, load_yaml(path), prefix="vehicle")
    assert params.j_r_kg_m2 == 1e-5
    with pytest.raises(ConfigError, match=r"vehicle\.mass_kg: expected a number, got 'heavy'"):
        from_dict(QuadrotorParams, {"mass_kg": "heavy"}, prefix="vehicle")
    with pytest.raises(ConfigError, match=r"vehicle\.mass_kg: expected a number, got '2.5'"):
        from_dict(QuadrotorParams, {"mass_kg": "2.5"}, prefix="vehicle")  # quoted: a string
