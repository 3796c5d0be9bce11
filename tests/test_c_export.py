"""quadgym-export --format c: the compiled C policy equals onnxruntime; it fits a Cortex-M4F."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from export_runs import edit_model, push_actions_out, rollout_observations, tiny_run

from quadgym.cli.export import main
from quadgym.evaluation import PPOAgent
from quadgym.export import OnnxPolicy, export_policy, sidecar_path
from quadgym.export.c_build import (
    ARM_GCC,
    build_host,
    cortex_m4_sizes,
    host_actions,
)
from quadgym.export.c_export import export_c

NO_ARM = shutil.which(ARM_GCC) is None or shutil.which("arm-none-eabi-size") is None
ARM_REASON = (
    f"{ARM_GCC} / arm-none-eabi-size not installed (Debian: apt-get install gcc-arm-none-eabi)"
)
MATH_H = {"tanhf", "expm1f", "expf", "erff"}  # what the generated code may call


@pytest.fixture(scope="module")
def exported(hover_run, tmp_path_factory) -> tuple[Path, Path, Path]:
    """``(onnx file, C directory, host program)`` of ``hover_run``."""
    if shutil.which("cc") is None:
        pytest.skip("no host C compiler: cc is not on PATH")
    out = tmp_path_factory.mktemp("exported")
    export_policy(hover_run, out / "onnx" / "policy.onnx", verify_samples=64)
    export_c(hover_run, out / "c", verify_samples=64)
    return out / "onnx" / "policy.onnx", out / "c", build_host(out / "c", out / "host")


def test_compiled_c_equals_onnxruntime_on_1000_rollout_observations(hover_run, exported):
    onnx_path, _, host = exported
    agent = PPOAgent.from_run(hover_run)
    obs = rollout_observations(agent)
    assert obs.shape == (1000, 26)
    got, expected = host_actions(host, obs), OnnxPolicy(onnx_path).act(obs)
    assert got.shape == (1000, 4) and np.std(got, axis=0).min() > 1e-3  # not one constant
    assert np.max(np.abs(got - expected)) <= 1e-5
    sb3, _ = agent.model.predict(agent.normalizer(obs), deterministic=True)
    assert np.max(np.abs(got - sb3)) <= 1e-5
    # Far outside the training statistics the folded observation clip (10 sigma) decides.
    far = obs[:50] * np.float32(1e4)
    assert np.abs(agent.normalizer(far)).max() == agent.normalizer.clip_obs
    assert np.max(np.abs(host_actions(host, far) - OnnxPolicy(onnx_path).act(far))) <= 1e-5


def test_nan_observation_gives_nan_actions(exported):
    """The documented contract: the function does not hide a bad sensor value."""
    obs = np.zeros((2, 26), np.float32)
    obs[1, 3] = np.nan
    got = host_actions(exported[2], obs)
    assert np.isfinite(got[0]).all() and np.isnan(got[1]).all()


def test_action_clipping_is_in_the_c_code(hover_run, tmp_path):
    """Mean actions beyond [-1, 1]: the C function clips like SB3's predict."""
    run = edit_model(hover_run, push_actions_out, copy_to=tmp_path / "run")
    export_c(run, tmp_path / "c", verify_samples=32)
    agent = PPOAgent.from_run(run)
    obs = rollout_observations(agent, n_envs=20, steps=5)
    got = host_actions(build_host(tmp_path / "c", tmp_path / "host"), obs)
    expected, _ = agent.model.predict(agent.normalizer(obs), deterministic=True)
    assert np.all(got[:, 0] == 1.0) and np.all(got[:, 1] == -1.0)
    assert np.max(np.abs(got - expected)) <= 1e-5


def test_sidecar_is_the_onnx_sidecar_and_the_header_its_contract(hover_run, exported):
    onnx_path, c_dir, _ = exported
    onnx_side = json.loads(sidecar_path(onnx_path).read_text())
    c_side = json.loads((c_dir / "policy.json").read_text())
    onnx_only = {"format", "onnx_file", "onnx_sha256", "opset", "input", "output"}
    c_only = {
        "format",
        "c_header",
        "c_source",
        "c_sha256",
        "c_function",
        "input",
        "output",
        "network",
    }
    assert {k: v for k, v in c_side.items() if k not in c_only} == {
        k: v for k, v in onnx_side.items() if k not in onnx_only
    }
    assert c_side["format"] == "quadgym-c-policy" and c_side["network"]["layer_sizes"] == [
        26,
        64,
        64,
        4,
    ]
    for key, name in (("header", "quadgym_policy.h"), ("source", "quadgym_policy.c")):
        digest = __import__("hashlib").sha256((c_dir / name).read_bytes()).hexdigest()
        assert c_side["c_sha256"][key] == digest
    header = (c_dir / "quadgym_policy.h").read_text()
    defines = dict(re.findall(r"^#define (QUADGYM_POLICY_\w+) (\S+)", header, re.M))
    assert defines["QUADGYM_POLICY_OBS_DIM"] == "26"
    assert defines["QUADGYM_POLICY_ACTION_DIM"] == "4"
    assert float(defines["QUADGYM_POLICY_CONTROL_HZ"].rstrip("f")) == c_side["control_hz"]
    indices = [
        (k, int(v))
        for k, v in defines.items()
        if k.startswith("QUADGYM_POLICY_OBS_") and k != "QUADGYM_POLICY_OBS_DIM"
    ]
    names = c_side["observation"]["names"]
    assert [i for _, i in indices] == list(range(len(names)))
    assert [k.removeprefix("QUADGYM_POLICY_OBS_") for k, _ in indices] == [n.upper() for n in names]
    source = (c_dir / "quadgym_policy.c").read_text()
    assert "malloc" not in source and re.findall(r"#include <(\w+\.h)>", source) == ["math.h"]


@pytest.mark.parametrize(
    "activation, arch",
    [
        ("relu", "[17, 5, 9]"),
        ("elu", "[33]"),
        ("leaky_relu", "[8, 8]"),
        ("gelu", "[12]"),
        ("silu", "[6, 20]"),
        ("tanh", "{pi: [], vf: [8]}"),
    ],
)
def test_every_config_activation_and_any_hidden_sizes(activation, arch, tmp_path):
    """Each activation quadgym configs allow, with output weights scaled so it shapes a(obs)."""
    run = tiny_run(
        tmp_path / "run",
        [f"ppo.policy_kwargs.activation_fn={activation}", f"ppo.policy_kwargs.net_arch={arch}"],
        steps=256,
    )

    def scale_output(model) -> None:  # ortho init gain 0.01: make the hidden layers count
        model.policy.action_net.weight *= 60.0

    edit_model(run, scale_output)
    export_policy(run, tmp_path / "p.onnx", verify_samples=32)
    result = export_c(run, tmp_path / "c", verify_samples=32)
    assert result.sidecar["network"]["activations"][:-1] == [activation] * (
        len(result.sidecar["network"]["layer_sizes"]) - 2
    )
    obs = rollout_observations(PPOAgent.from_run(run), n_envs=50, steps=4)
    got = host_actions(build_host(tmp_path / "c", tmp_path / "host"), obs)
    expected = OnnxPolicy(tmp_path / "p.onnx").act(obs)
    assert np.std(expected, axis=0).min() > 1e-2
    assert np.max(np.abs(got - expected)) <= 1e-5


def test_unsupported_activation_is_one_line(hover_run, tmp_path, capsys):
    import torch

    def softsign(model) -> None:  # rebuilt so by PPO.load
        model.policy_kwargs["activation_fn"] = torch.nn.Softsign

    run = edit_model(hover_run, softsign, copy_to=tmp_path / "run")
    assert main([str(run), "--format", "c", "--out", str(tmp_path / "c")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.splitlines() == [
        "quadgym-export: error: RUN: ppo.policy_kwargs.activation_fn: Softsign cannot be "
        "exported (allowed: tanh, relu, elu, leaky_relu, gelu, silu)"
    ]
    assert not (tmp_path / "c").exists()


def test_cli_writes_the_three_files(hover_run, tmp_path, capsys):
    out_dir = str(tmp_path / "fw")
    assert main([str(hover_run), "--format", "c", "--out", out_dir, "--verify-samples", "32"]) == 0
    out = capsys.readouterr().out
    assert "6148 float32 parameters" in out and "matches SB3" in out
    assert sorted(p.name for p in (tmp_path / "fw").iterdir()) == [
        "policy.json",
        "quadgym_policy.c",
        "quadgym_policy.h",
    ]


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--format", "tflite"], r"argument --format: invalid choice: 'tflite'"),
        (["--format", "c", "RUN=missing"], r"RUN: run directory .* does not exist"),
        (["--format", "c", "OUT=policy.onnx"], r"--out: .*name a directory, not a \.onnx file"),
        (["--format", "c", "OUT=file"], r"--out: .*is a file; --format c needs a directory"),
        (
            ["--format", "c", "OUT=/proc"],
            r"--out: '/proc/quadgym-c/quadgym_policy.h': cannot",
        ),
        # Found only at the third file: the two written before it are removed again.
        (["--format", "c", "OUT=json-is-dir"], r"--out: '.*policy.json': cannot write"),
    ],
)
def test_cli_errors_exit_2_and_write_nothing(argv, message, hover_run, tmp_path, capsys):
    run, out = str(hover_run), tmp_path / "out"
    if "RUN=missing" in argv:
        run = str(tmp_path / "nowhere")
    if "OUT=policy.onnx" in argv:
        out = tmp_path / "policy.onnx"
    if "OUT=file" in argv:
        out.write_text("not a directory")
    if "OUT=/proc" in argv:
        out = Path("/proc/quadgym-c")
    if "OUT=json-is-dir" in argv:
        (out / "policy.json").mkdir(parents=True)
    argv = [a for a in argv if "=" not in a]
    before = sorted(tmp_path.rglob("*"))
    assert main([run, "--out", str(out), *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("quadgym-export: error: "), err
    assert re.search(message, err), err
    assert sorted(tmp_path.rglob("*")) == before


@pytest.mark.skipif(NO_ARM, reason=ARM_REASON)
def test_cross_compiles_for_cortex_m4f_with_math_h_only(exported, tmp_path):
    """The Crazyflie 2.x's STM32F405 build: sizes reported; only math.h symbols needed."""
    c_dir = exported[1]
    sizes = cortex_m4_sizes(c_dir, tmp_path / "policy.o")
    n_params = 26 * 64 + 64 + 64 * 64 + 64 + 64 * 4 + 4
    # Weights, biases and the 3 x 26 normalization constants are float32 in .rodata.
    assert sizes[".rodata"] == 4 * (n_params + 3 * 26)
    assert sizes[".text"] > 0 and sizes[".data"] == 0
    assert sizes[".bss"] == 2 * 4 * 64  # the two static work buffers, no heap
    assert sizes["flash"] == sizes[".text"] + sizes[".rodata"] <= 32 * 1024
    nm = subprocess.run(
        ["arm-none-eabi-nm", "-u", str(tmp_path / "policy.o")],
        capture_output=True,
        text=True,
        check=True,
    )
    undefined = {line.split()[-1] for line in nm.stdout.splitlines() if line.strip()}
    assert undefined and undefined <= MATH_H, undefined


def test_small_variance_entries_keep_the_float64_normalization(tmp_path):
    """mean = mean_hi + mean_lo in C: for an entry with a tiny variance (std = sqrt(epsilon)
    = 1e-4, VecNormalize's floor) near a mean float32 cannot hold, the C normalization equals
    float64's; one float32 mean would miss the export's 1e-5."""
    from quadgym.evaluation.agents import ObsNormalizer
    from quadgym.export.c_source import FoldedNormalization, render_header, render_source
    from quadgym.export.extract import Dense

    d, gain = 3, np.float32(0.3)  # |gain * z| stays inside the action clip
    mean = np.array([1.0 / 3.0, 2.0 / 3.0, 0.1])
    norm = ObsNormalizer(mean, np.full(d, 1e-12), clip_obs=10.0, epsilon=1e-8)
    folded = FoldedNormalization.from_normalizer(norm, d)
    assert np.all(folded.mean_lo != 0)
    layers = [Dense(np.eye(d, dtype=np.float32) * gain, np.zeros(d, np.float32), "identity")]
    side = {
        "observation": {"names": ["a", "b", "c"]},
        "action": {"mode": "rotor"},
        "source": {"model": "synthetic", "num_timesteps": 0},
        "quadgym_version": "test",
        "control_hz": 50.0,
        "dt_s": 0.02,
    }
    (tmp_path / "quadgym_policy.h").write_text(render_header(side, [d, d], d * d + d))
    (tmp_path / "quadgym_policy.c").write_text(render_source(layers, folded, side))
    rng = np.random.default_rng(0)
    obs = (mean + rng.integers(-30, 31, size=(300, d)) * 1e-5).astype(np.float32)
    got = host_actions(build_host(tmp_path, tmp_path / "host"), obs)
    expected = gain * norm(obs)  # ObsNormalizer: float64, then float32
    assert 2.0 < np.abs(norm(obs)).max() < 10.0  # several sigma, unclipped
    assert np.max(np.abs(got - expected)) <= 1e-6
    one_float32_mean = (obs - mean.astype(np.float32)) / np.float32(1e-4)
    assert np.max(np.abs(gain * one_float32_mean - expected)) > 1e-5


CRAZYFLIE_STUB = """/* Stand-ins for the Crazyflie types the sketch uses (stabilizer_types.h). */
#include <stdbool.h>
#include <stdint.h>
typedef struct { float x, y, z; } vec3_stub_t;
typedef struct { float x, y, z, w; } quaternion_t;
typedef struct { quaternion_t attitudeQuaternion; vec3_stub_t position, velocity; } state_t;
typedef struct { vec3_stub_t gyro; } sensorData_t; /* deg/s */
typedef struct { vec3_stub_t position; } setpoint_t;
typedef enum { controlModeLegacy, controlModeForceTorque } control_mode_t;
typedef struct {
    float thrustSi, torqueX, torqueY, torqueZ;
    control_mode_t controlMode;
} control_t;
typedef uint32_t stabilizerStep_t;
#define RATE_100_HZ 100
#define RATE_DO_EXECUTE(RATE_HZ, TICK) ((TICK) % (1000 / (RATE_HZ)) == 0)
"""
SKETCH_MAIN = """#include <stdio.h>
#include "sketch.c"
int main(void)
{
    state_t st;
    sensorData_t imu;
    setpoint_t sp;
    control_t c;
    float obs[QUADGYM_POLICY_OBS_DIM];
    int i;
    if (scanf("%f %f %f %f %f %f %f %f %f %f %f %f %f %f %f %f", &st.position.x,
              &st.position.y, &st.position.z, &st.velocity.x, &st.velocity.y, &st.velocity.z,
              &st.attitudeQuaternion.w, &st.attitudeQuaternion.x, &st.attitudeQuaternion.y,
              &st.attitudeQuaternion.z, &imu.gyro.x, &imu.gyro.y, &imu.gyro.z, &sp.position.x,
              &sp.position.y, &sp.position.z) != 16) {
        return 1;
    }
    controllerOutOfTreeInit();
    controllerOutOfTree(&c, &sp, &imu, &st, 0);
    observe(&st, &imu, obs);
    for (i = 0; i < QUADGYM_POLICY_OBS_DIM; ++i) printf("%.9g ", (double)obs[i]);
    for (i = 0; i < 4; ++i) printf("%.9g ", (double)force_N[i]);
    printf("%.9g %.9g %.9g %.9g %d\\n", (double)c.thrustSi, (double)c.torqueX,
           (double)c.torqueY, (double)c.torqueZ, (int)c.controlMode);
    return 0;
}
"""


ARM_M, THRUST_TO_TORQUE = 0.046, 0.005964552  # Crazyflie power_distribution_quadrotor.c


def build_sketch(tmp_path: Path, c_dir: Path, side: dict) -> Path:
    """docs/deploy.md's Crazyflie sketch + SKETCH_MAIN, its constants from the sidecar."""
    from quadgym.export.c_build import WARNINGS
    from quadgym.export.c_source import c_float

    text = (Path(__file__).resolve().parents[1] / "docs" / "deploy.md").read_text()
    sketch = text.split("#### Sketch: a Crazyflie out-of-tree controller", 1)[1]
    (tmp_path / "sketch.c").write_text(sketch.split("```c\n", 1)[1].split("```", 1)[0])
    (tmp_path / "controller.h").write_text(CRAZYFLIE_STUB)
    (tmp_path / "main.c").write_text(SKETCH_MAIN)
    veh, act = side["vehicle"], side["action"]
    consts = {
        "HOVER_CMD": act["hover_command_rad_s"],
        "CMD_SCALE": act["command_scale_rad_s"],
        "MOTOR_GAIN": veh["motor_gain"],
        "K_F": veh["k_f_N_s2"],
        "OMEGA_HOVER": veh["omega_hover_rad_s"],
        "LAG_ALPHA": 1.0 - np.exp(-side["dt_s"] / veh["tau_motor_s"]),
        "ARM_LENGTH_M": ARM_M,
        "THRUST_TO_TORQUE": THRUST_TO_TORQUE,
    }
    defines = [f"-D{k}={c_float(v)}" for k, v in consts.items()]
    sources = [str(tmp_path / "main.c"), str(c_dir / "quadgym_policy.c")]
    exe = tmp_path / "sketch"
    cmd = ["cc", "-std=c99", *WARNINGS, "-I", str(tmp_path), "-I", str(c_dir), *defines]
    subprocess.run([*cmd, *sources, "-lm", "-o", str(exe)], check=True, capture_output=True)
    return exe


def test_deploy_md_crazyflie_sketch_converts_frames_and_mixes_like_the_firmware(exported, tmp_path):
    """The sketch in docs/deploy.md, compiled against stand-ins for the firmware types: a
    Crazyflie (x fwd, y left, z up) state becomes quadgym's NED/FRD observation, the policy
    acts as onnxruntime does, and the firmware's force/torque mix gives back the rotor forces."""
    from quadgym.tasks.core import quaternion_from_euler, quaternion_to_rotation

    onnx_path, c_dir, _ = exported
    side = json.loads((c_dir / "policy.json").read_text())
    veh, act = side["vehicle"], side["action"]
    exe = build_sketch(tmp_path, c_dir, side)
    phi, theta, psi = 0.2, -0.3, 0.5  # Z-Y-X Euler angles in the Crazyflie's axes
    pos, vel = np.array([0.3, -0.2, 1.1]), np.array([0.5, 0.1, -0.2])
    gyro_deg_s, target = np.array([10.0, -20.0, 30.0]), np.array([0.1, 0.2, 1.0])
    q = np.array(quaternion_from_euler(phi, theta, psi))
    values = np.concatenate([pos, vel, q, gyro_deg_s, target])
    stdin = " ".join(f"{v:.17g}" for v in values)
    proc = subprocess.run([str(exe)], input=stdin, capture_output=True, text=True, check=True)
    out = np.array(proc.stdout.split(), dtype=np.float64)
    obs, force, (thrust, tx, ty, tz, mode) = out[:26], out[26:30], out[30:]

    d = np.array([1.0, -1.0, -1.0])
    np.testing.assert_allclose(obs[0:3], d * pos - d * target, atol=1e-6)
    np.testing.assert_allclose(obs[3:6], d * vel, atol=1e-6)
    # Flipping y and z turns (phi, theta, psi) into (phi, -theta, -psi): quadgym's R of those.
    ned = quaternion_to_rotation(*quaternion_from_euler(phi, -theta, -psi))
    np.testing.assert_allclose(obs[6:15], ned, atol=1e-6)
    np.testing.assert_allclose(obs[15:18], d * np.radians(gyro_deg_s), atol=1e-6)
    # The policy saw this observation with hover rotors and no previous action (a reset).
    before = obs.copy()
    before[18:22] = (veh["omega_hover_rad_s"] / veh["motor_gain"] - act["hover_command_rad_s"]) / (
        act["command_scale_rad_s"]
    )
    before[22:26] = 0.0
    a = OnnxPolicy(onnx_path).act(before.astype(np.float32))
    np.testing.assert_allclose(obs[22:26], a, atol=1e-5)
    omega = veh["motor_gain"] * (act["hover_command_rad_s"] + act["command_scale_rad_s"] * a)
    np.testing.assert_allclose(force, veh["k_f_N_s2"] * omega**2, rtol=1e-5)
    # The firmware's powerDistributionForceTorque gives back the same four forces.
    arm = 0.707106781 * ARM_M
    r, p, y = 0.25 / arm * tx, 0.25 / arm * ty, 0.25 * tz / THRUST_TO_TORQUE
    mixed = thrust / 4 + np.array([-r - p - y, -r + p + y, r + p - y, r - p + y])
    assert mode == 1  # controlModeForceTorque
    np.testing.assert_allclose(mixed, force, rtol=1e-5, atol=1e-9)
