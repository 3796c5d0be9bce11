"""quadgym.config: dataclass loading errors name the key; atomic writes leave no partial file."""

from __future__ import annotations

import os
import re
import stat

import pytest

from quadgym.config import ConfigError, parse_overrides
from quadgym.envs import load_task_config
from quadgym.files import atomic_write_bytes, atomic_write_text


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


def test_a_path_must_exist_and_only_bare_names_are_packaged(tmp_path, monkeypatch):
    import gymnasium as gym

    import quadgym  # noqa: F401  (registers the env ids)
    from quadgym.config import CONFIG_DIR, resolve_config_path

    assert resolve_config_path("waypoint_ppo") == CONFIG_DIR / "waypoint_ppo.yaml"
    assert resolve_config_path("hover", "task") == CONFIG_DIR / "task" / "hover.yaml"
    monkeypatch.chdir(tmp_path)  # no waypoint_ppo.yaml here
    for path in ("/nope/waypoint_ppo.yaml", "waypoint_ppo.yaml", "./waypoint_ppo", "x.yml"):
        with pytest.raises(ConfigError, match=re.escape(f"'{path}' does not exist")):
            resolve_config_path(path)
    with pytest.raises(ConfigError, match=re.escape("'/nope/waypoint.yaml' does not exist")):
        gym.make("quadgym/Hover-v0", config="/nope/waypoint.yaml")
    packaged = r"\['crazyflie2', 'iron_drone', 'racer_5in'\]"
    with pytest.raises(ConfigError, match=r"no packaged config named 'nosuch'.*" + packaged):
        resolve_config_path("nosuch", "vehicle")
    (tmp_path / "mine.yaml").write_text("control_hz: 100\n")
    assert load_task_config("hover", "mine.yaml").control_hz == 100


@pytest.mark.parametrize(
    ("data", "message"),
    [
        (
            b"a: 1\nb:\n  c: 2\n  c: 3\n",
            r"x\.yaml: duplicate key 'c' at line 4 \(first at line 3\)",
        ),
        (b"a: [1\n", r"x\.yaml: invalid YAML \(line 2, column 1\)"),
        (b"a: \xe9t\xe9\n", r"x\.yaml: not UTF-8 text \(byte 0xe9 at offset 3\)"),
        (b"- 1\n", r"x\.yaml: top level must be a mapping"),
    ],
)
def test_bad_yaml_files_name_the_file_and_the_problem(tmp_path, data, message):
    from quadgym.config import load_yaml

    path = tmp_path / "x.yaml"
    path.write_bytes(data)
    with pytest.raises(ConfigError, match=message):
        load_yaml(path)


def test_empty_file_warns_and_merge_keys_still_work(tmp_path):
    from quadgym.config import load_yaml

    path = tmp_path / "e.yaml"
    path.write_text("# nothing\n")
    with pytest.warns(UserWarning, match="e.yaml is empty: only the defaults are used"):
        assert load_yaml(path) == {}
    path.write_text("base: &b {x: 1}\nderived:\n  <<: *b\n  y: 2\n")
    assert load_yaml(path)["derived"] == {"x": 1, "y": 2}


@pytest.mark.parametrize("raw", [".inf", "-.inf", ".nan", "1e999"])
def test_non_finite_numbers_are_rejected_naming_the_key(raw):
    overrides = parse_overrides([f"termination.ground_z_m={raw}"])
    with pytest.raises(ConfigError, match=r"^termination\.ground_z_m: expected a finite number"):
        load_task_config("hover", **overrides)
    with pytest.raises(ConfigError, match="override 'x=\\[1': invalid YAML"):
        parse_overrides(["x=[1"])


def test_integers_may_be_written_2e6_or_2_000_000_but_not_2_5():
    from quadgym.training import load_train_config

    for raw in ("2e6", "2_000_000", "2.0e6"):
        assert load_train_config(None, [f"train.total_timesteps={raw}"]).train.total_timesteps == (
            2_000_000
        )
    with pytest.raises(ConfigError, match=r"train\.total_timesteps: expected an integer"):
        load_train_config(None, ["train.total_timesteps=2.5e0"])
