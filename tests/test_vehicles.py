"""Vehicle presets, rotor layouts and the motor model (docs/vehicles.md, docs/model.md).

Expectations come from the model: the mixer and its inverse are inverse maps, hover needs
``m g / (4 K_f)`` per rotor on any centred layout, a first-order lag reaches 1 - 1/e at its
time constant, and an "x" vehicle is the "+" vehicle with its body frame turned by 45 degrees,
so the two fly the same closed loop.
"""

from __future__ import annotations

import dataclasses
import math
import subprocess
import sys

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from quadgym.config import ConfigError, load_yaml, resolve_config_path
from quadgym.controllers.lqi import LQIController
from quadgym.controllers.lqr import LQRController
from quadgym.controllers.pid import PIDController
from quadgym.dynamics import (
    QuadrotorDynamics,
    QuadrotorParams,
    hover_state,
    inverse_mix,
    inverse_mixer_matrix,
    mix,
    mix_prioritized,
    mixer_matrix,
)
from quadgym.dynamics import state as S

PRESETS = ("iron_drone", "crazyflie2", "racer_5in")
P = QuadrotorParams()
LAYOUTS = {
    "+": P,
    "x": P.replace(layout="x"),
    "x, crazyflie spins": P.replace(layout="x", rotor_spin=(-1, 1, -1, 1)),
    "H frame": P.replace(layout="custom", rotor_angles_deg=(30.0, 150.0, 210.0, 330.0)),
    "+ as custom": P.replace(layout="custom", rotor_angles_deg=(0.0, 90.0, 180.0, 270.0)),
    **{name: QuadrotorParams.from_yaml(name) for name in PRESETS[1:]},
}


# ------------------------------------------------------------------------ mixer
@pytest.mark.parametrize("name", list(LAYOUTS))
def test_mixer_and_inverse_round_trip(name):
    params = LAYOUTS[name]
    np.testing.assert_allclose(
        mixer_matrix(params) @ inverse_mixer_matrix(params), np.eye(4), atol=1e-12
    )
    rng = np.random.default_rng(1)
    h = params.omega_hover_rad_s
    omega = h * (1.0 + 0.2 * rng.uniform(-1, 1, (50, 4)))
    wrench = mix(omega, params)
    np.testing.assert_allclose(inverse_mix(wrench, params, saturate=False), omega**2, rtol=1e-10)
    np.testing.assert_allclose(
        mix(np.sqrt(inverse_mix(wrench, params)), params),
        wrench,
        rtol=1e-10,
        atol=1e-12 * params.hover_thrust_N,
    )
    # the prioritized allocator mixes a feasible wrench exactly
    sq, sign, rp, yaw = mix_prioritized(wrench, params)
    np.testing.assert_allclose(sq, omega**2, rtol=1e-9)
    assert (sign == 0).all() and (rp == 1).all() and (yaw == 1).all()


@pytest.mark.parametrize("name", list(LAYOUTS))
def test_mixer_columns_are_the_rotor_moments(name):
    """Column i: thrust K_f, moment r_i x (0, 0, -K_f) = (-y_i K_f, x_i K_f), yaw s_i K_M."""
    params = LAYOUTS[name]
    x, y = params.rotor_positions_m
    kf, km = params.k_f_N_s2, params.k_m_Nm_s2
    for i, angle in enumerate(params.angles_deg):
        assert math.hypot(x[i], y[i]) == pytest.approx(params.arm_length_m, rel=1e-12)
        assert math.degrees(math.atan2(y[i], x[i])) % 360 == pytest.approx(angle % 360, abs=1e-9)
        want = [kf, -y[i] * kf, x[i] * kf, params.rotor_spin[i] * km]
        np.testing.assert_allclose(mixer_matrix(params)[:, i], want, rtol=1e-12, atol=1e-20)


def test_plus_layout_mixer_is_the_seed_matrix_bit_for_bit():
    kf, km, arm = P.k_f_N_s2, P.k_m_Nm_s2, P.arm_length_m
    seed = np.array(
        [
            [kf, kf, kf, kf],
            [0.0, -arm * kf, 0.0, arm * kf],
            [arm * kf, 0.0, -arm * kf, 0.0],
            [km, -km, km, -km],
        ]
    )
    assert np.array_equal(mixer_matrix(P), seed)


@pytest.mark.parametrize("name", list(LAYOUTS))
def test_model_wrench_matches_the_mixer_matrix(name):
    """The right-hand side's body moments are ``M Omega^2`` of the layout (both code paths)."""
    params = LAYOUTS[name].replace(gyroscopic=False, rotational_drag=False)
    x = hover_state(params)[0]
    x[S.ROTORS] *= [1.05, 0.97, 1.02, 0.99]
    d = QuadrotorDynamics(params).derivatives(x[None], x[None, S.ROTORS] / params.motor_gain)[0]
    wrench = mixer_matrix(params) @ x[S.ROTORS] ** 2
    inertia = np.array([params.ixx_kg_m2, params.iyy_kg_m2, params.izz_kg_m2])
    np.testing.assert_allclose(d[S.BODY_RATES] * inertia, wrench[1:], rtol=1e-9, atol=1e-18)
    g = params.gravity_m_s2
    assert d[S.W] == pytest.approx(g - wrench[0] / params.mass_kg, rel=1e-12)


# ------------------------------------------------------------------------ presets
@pytest.mark.parametrize("name", PRESETS)
def test_preset_hover_speed_and_equilibrium_under_its_own_layout(name):
    params = QuadrotorParams.from_yaml(name)
    m, g, n = params.mass_kg, params.gravity_m_s2, 4
    assert params.omega_hover_rad_s == pytest.approx(
        math.sqrt(m * g / (n * params.k_f_N_s2)), rel=1e-14
    )
    x = hover_state(params, position=(0.0, 0.0, -1.0))
    cmd = np.full((1, 4), params.omega_hover_cmd_rad_s)
    deriv = QuadrotorDynamics(params).derivatives(x, cmd)[0]
    assert np.abs(deriv).max() < 1e-9 * params.omega_hover_rad_s
    # the hover command is inside the command range, with margin for control
    assert params.omega_cmd_min_rad_s < params.omega_hover_cmd_rad_s
    assert params.max_thrust_N > 1.4 * params.hover_thrust_N


@pytest.mark.parametrize("name", PRESETS)
def test_preset_file_gives_every_field(name):
    raw = load_yaml(resolve_config_path(name, "vehicle"))
    assert sorted(raw) == sorted(f.name for f in dataclasses.fields(QuadrotorParams))


def test_crazyflie_preset_needs_a_fast_control_rate_and_physics_step():
    params = QuadrotorParams.from_yaml("crazyflie2")
    assert params.control_hz >= 100
    physics_step_s = 1.0 / (params.control_hz * params.physics_substeps)
    assert physics_step_s < 0.25 * params.tau_motor_s  # resolves the spin-up lag
    assert params.layout == "x" and params.tau_motor_down_s > params.tau_motor_s


@pytest.mark.parametrize("tau_scale", [0.5, 1.0, 2.0])  # hover_crazyflie_ppo's tau_motor range
def test_crazyflie_rotor_flight_at_one_substep_is_the_fine_integration(tau_scale):
    """configs/hover_crazyflie_ppo.yaml trains at 1 physics substep of 10 ms: 1 s of rotor
    commands within 2 % of hover ends within 0.1 mm (and 1 mrad) of 32 substeps."""
    base = QuadrotorParams.from_yaml("crazyflie2")
    params = base.replace(
        tau_motor_s=tau_scale * base.tau_motor_s,
        tau_motor_down_s=tau_scale * base.tau_motor_down_s,
    )
    rng = np.random.default_rng(0)
    n, dt = 16, 1.0 / params.control_hz
    hover = params.omega_hover_rad_s / params.motor_gain
    cmds = hover * (1.0 + 0.02 * rng.uniform(-1.0, 1.0, (round(1.0 / dt), n, 4)))
    start = np.repeat(hover_state(params).reshape(1, -1), n, axis=0)
    coarse, fine = start.copy(), start.copy()
    one, many = QuadrotorDynamics(params, dt, 1), QuadrotorDynamics(params, dt, 32)
    for cmd in cmds:
        coarse, fine = one.step(coarse, cmd), many.step(fine, cmd)
    moved = np.abs(fine[:, S.POSITION] - start[:, S.POSITION]).max()
    assert moved > 0.3  # the commands do move the vehicle (0.45-0.8 m)
    assert np.abs(coarse[:, S.POSITION] - fine[:, S.POSITION]).max() < 1e-4
    assert np.abs(coarse[:, S.EULER] - fine[:, S.EULER]).max() < 1e-3


# ------------------------------------------------------------------------ motor lag
@pytest.mark.parametrize("name", ["crazyflie2", "iron_drone"])
def test_asymmetric_lag_step_up_and_down_reach_63_percent_at_their_time_constants(name):
    params = QuadrotorParams.from_yaml(name)
    if params.tau_motor_down_s is None:
        params = params.replace(tau_motor_down_s=3.0 * params.tau_motor_s)
    lo, hi = 0.4 * params.omega_hover_rad_s, 1.2 * params.omega_hover_rad_s
    for start, target, tau in ((lo, hi, params.tau_motor_s), (hi, lo, params.tau_motor_down_s)):
        x = np.zeros((1, 16))
        x[0, S.ROTORS] = start
        cmd = np.full((1, 4), target / params.motor_gain)
        # rotor rows only depend on the rotors: the rigid body may do what it likes
        x1 = QuadrotorDynamics(params, dt=tau, substeps=200).step(x, cmd)
        frac = (x1[0, S.ROTORS] - start) / (target - start)
        np.testing.assert_allclose(frac, 1.0 - math.exp(-1.0), rtol=1e-9)


def test_symmetric_lag_is_unchanged_when_tau_down_equals_tau_up():
    x = hover_state(P) + np.r_[np.zeros(12), [10.0, -5.0, 3.0, -8.0]]
    cmd = np.array([[150.0, 160.0, 140.0, 155.0]])
    same = QuadrotorDynamics(P.replace(tau_motor_down_s=P.tau_motor_s), dt=0.02).step(x, cmd)
    np.testing.assert_allclose(same, QuadrotorDynamics(P, dt=0.02).step(x, cmd), rtol=1e-14)


# ------------------------------------------------------------------------ bad vehicle files
def _write_preset_without(tmp_path, drop=None, **changes):
    raw = load_yaml(resolve_config_path("iron_drone", "vehicle"))
    raw = {k: v for k, v in raw.items() if k != drop} | changes
    import yaml

    path = tmp_path / "vehicle.yaml"
    path.write_text(yaml.safe_dump(raw))
    return path


@pytest.mark.parametrize(
    ("drop", "changes", "match"),
    [
        ("k_f_N_s2", {}, r"^.*vehicle\.k_f_N_s2 is missing in .*vehicle\.yaml"),
        ("layout", {}, r"vehicle\.layout is missing"),
        (None, {"mass_kg": -0.1}, r"^mass_kg must be a finite number > 0, got -0\.1$"),
        (None, {"mass_kg": None}, r"^vehicle\.mass_kg: expected a number, got None$"),
        (None, {"arm_length_m": 0.0}, r"^arm_length_m must be a finite number > 0"),
        (None, {"layout": "custom", "rotor_angles_deg": []}, r"rotor_angles_deg: expected 4"),
        (None, {"layout": "custom"}, r"^rotor_angles_deg must list 4 arm angles"),
        (None, {"layout": "hexa"}, r"^vehicle\.layout: 'hexa' is not allowed"),
        (None, {"rotor_angles_deg": [0, 90, 180, 270]}, r"only read with layout 'custom'"),
        (None, {"layout": "custom", "rotor_angles_deg": [0, 90, 180, 90]}, r"distinct arms"),
        (None, {"layout": "custom", "rotor_angles_deg": [0, 80, 180, 270]}, r"centre the rotors"),
        (None, {"rotor_spin": [1, 1, 1, -1]}, r"^rotor_spin must be 4 signs"),
        (None, {"tau_motor_down_s": 0.0}, r"^tau_motor_down_s must be a finite number > 0"),
        (None, {"rotor_radius_m": -0.1}, r"^rotor_radius_m must be a finite number > 0"),
        (None, {"physics_substeps": 0}, r"^physics_substeps must be an integer >= 1"),
        (None, {"control_hz": 0.0}, r"^control_hz must be a finite number > 0"),
    ],
)
def test_bad_vehicle_file_is_one_line_naming_the_field(tmp_path, drop, changes, match):
    path = _write_preset_without(tmp_path, drop, **changes)
    with pytest.raises(ConfigError, match=match) as info:
        QuadrotorParams.from_yaml(path)
    assert "\n" not in str(info.value)


def test_bad_vehicle_file_exits_2_with_one_line_from_the_cli(tmp_path):
    path = _write_preset_without(tmp_path, "izz_kg_m2")
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "quadgym",
            "evaluate",
            "--controller",
            "pid",
            "--episodes",
            "1",
            "--set",
            f"vehicle={path}",
            "--out",
            str(tmp_path / "out"),
            "--no-plots",
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "izz_kg_m2 is missing" in lines[0], proc.stderr
    assert not (tmp_path / "out").exists()


# ------------------------------------------------------------------------ x is + turned by 45
QUARTER = Rotation.from_euler("z", 45.0, degrees=True)


def plus_state_of_x_state(x_state: np.ndarray) -> np.ndarray:
    """The same physical state in the frame of the "+" vehicle: ``R_+ = R_x Rz(45 deg)``."""
    out = x_state.copy()
    for row, xs in zip(out, x_state):
        r_x = Rotation.from_euler("ZYX", xs[[S.PSI, S.THETA, S.PHI]])
        row[[S.PSI, S.THETA, S.PHI]] = (r_x * QUARTER).as_euler("ZYX")
        for sl in (S.BODY_RATES, S.BODY_VELOCITY):
            row[sl] = QUARTER.inv().apply(xs[sl])  # body vectors in the turned body frame
    return out


def turn_by_45(size: int, pairs) -> np.ndarray:
    """``T`` with ``e_+ = T e_x``: each (x, y) pair of components turned by Rz(-45 deg)."""
    c = math.sqrt(0.5)
    t = np.eye(size)
    for i, j in pairs:
        t[np.ix_([i, j], [i, j])] = [[c, c], [-c, c]]
    return t


STATE_PAIRS = [(S.PHI, S.THETA), (S.P, S.Q), (S.U, S.V), (S.X, S.Y)]
PLUS = P.replace(k_r_Nm_s_rad=0.0)  # rotational drag acts on Euler rates: frame-dependent
X_VEHICLE = PLUS.replace(layout="x")  # I_xx = I_yy: the same rigid body, arms turned by 45


@pytest.mark.parametrize("design", ["lag_aware", "rigid_body", "lqi"])
def test_x_and_plus_have_the_same_lqr_closed_loop_in_the_turned_frame(design):
    """``K_x = S^T K_+ T`` (S turns the body moments for the wrench design), so
    ``A_x - B_x K_x = T^-1 (A_+ - B_+ K_+) T``: the same closed loop."""
    from quadgym.controllers.lqi import augmented_plant, design_lqi, load_lqi_config
    from quadgym.controllers.lqr import design_lqr, load_lqr_config

    if design == "lqi":
        cfg, dt = load_lqi_config(), 0.02
        k_x, k_p = design_lqi(X_VEHICLE, cfg, dt), design_lqi(PLUS, cfg, dt)
        (a_x, b_x), (a_p, b_p) = augmented_plant(X_VEHICLE, dt), augmented_plant(PLUS, dt)
        t = turn_by_45(20, [*STATE_PAIRS, (16, 17)])  # and the x, y integrals
        inputs = np.eye(4)
    else:
        cfg = load_lqr_config(design)
        k_x, a_x, b_x = design_lqr(X_VEHICLE, cfg)
        k_p, a_p, b_p = design_lqr(PLUS, cfg)
        t = turn_by_45(k_x.shape[1], STATE_PAIRS)
        inputs = turn_by_45(4, [(1, 2)]) if design == "rigid_body" else np.eye(4)
    scale = np.abs(k_p).max()
    np.testing.assert_allclose(k_x, inputs.T @ k_p @ t, atol=1e-6 * scale)
    closed_x, closed_p = a_x - b_x @ k_x, a_p - b_p @ k_p
    np.testing.assert_allclose(closed_x, np.linalg.solve(t, closed_p @ t), atol=1e-6)
    eig = np.sort_complex(np.linalg.eigvals(closed_x))
    np.testing.assert_allclose(eig, np.sort_complex(np.linalg.eigvals(closed_p)), atol=1e-6)


def _fly_both(controller: str, size: float):
    """Position tracks (steps, N, 3) of the x and the + vehicle from the same physical starts."""
    make = {
        "lqr-lag": lambda p: LQRController.from_config(p, "lag_aware"),
        "lqi": lambda p: LQIController.from_config(p, dt=0.02),
        "pid": lambda p: PIDController.from_config(p, dt=0.02),
    }[controller]
    rng = np.random.default_rng(5)
    target = np.array([0.5, -0.3, -2.0])
    start_x = hover_state(X_VEHICLE, 4, position=target)
    start_x[:, :12] += rng.uniform(-size, size, (4, 12)) * np.r_[np.ones(9), np.full(3, 10.0)]
    states = {"x": start_x, "+": plus_state_of_x_state(start_x)}
    yaw_target = {"x": 0.0, "+": math.pi / 4}  # the same physical heading
    runs = {}
    for key, params in (("x", X_VEHICLE), ("+", PLUS)):
        ctrl, dyn, x = make(params), QuadrotorDynamics(params, dt=0.02), states[key]
        track = []
        for _ in range(100):
            x = dyn.step(x, ctrl.act(x, target, target_yaw=yaw_target[key]))
            track.append(x[:, S.POSITION].copy())
        runs[key] = np.array(track)
    return runs["x"], runs["+"], start_x[:, S.POSITION]


@pytest.mark.parametrize("controller", ["pid", "lqr-lag", "lqi"])
def test_x_and_plus_fly_the_same_trajectories_up_to_second_order(controller):
    """The nonlinear closed loops agree to first order in the start's size: the loops feed
    back Euler angles (LQR) or build the heading set point (PID) in their own body frame,
    which differ between the frames at second order. Halving the start quarters the gap."""
    gaps = []
    for size in (0.05, 0.025):
        track_x, track_p, start = _fly_both(controller, size)
        moved = np.abs(track_x - start).max()
        gap = np.abs(track_x - track_p).max()
        assert gap < 0.05 * moved, (size, gap, moved)
        gaps.append(gap)
    assert gaps[1] < 0.35 * gaps[0], gaps  # second order: 1/4 (first order would be 1/2)


# ------------------------------------------------------------------------ baselines per preset
@pytest.mark.parametrize("name", PRESETS)
@pytest.mark.parametrize("controller", ["lqr-lag", "lqr-rigid", "lqi", "pid"])
def test_every_baseline_holds_hover_on_every_preset(name, controller):
    """From +-0.5 m, +-0.2 rad, +-0.3 m/s: every start within 5 cm of the target after 8 s,
    level and never near the ground (the evaluation figures are benchmarks/bench_vehicles.py)."""
    params = QuadrotorParams.from_yaml(name)
    dt = 1.0 / params.control_hz
    make = {
        "lqr-lag": lambda: LQRController.from_config(params, "lag_aware"),
        "lqr-rigid": lambda: LQRController.from_config(params, "rigid_body"),
        "lqi": lambda: LQIController.from_config(params, dt=dt),
        "pid": lambda: PIDController.from_config(params, dt=dt),
    }[controller]
    ctrl, dyn = make(), QuadrotorDynamics(params, dt=dt, substeps=params.physics_substeps)
    rng = np.random.default_rng(2)
    target = np.array([0.0, 0.0, -2.0])
    x = hover_state(params, 6, position=target)
    x[:, S.POSITION] += rng.uniform(-0.5, 0.5, (6, 3))
    x[:, S.EULER] += rng.uniform(-0.2, 0.2, (6, 3))
    x[:, S.BODY_VELOCITY] += rng.uniform(-0.3, 0.3, (6, 3))
    lowest = np.inf
    for _ in range(round(8.0 / dt)):
        x = dyn.step(x, ctrl.act(x, target_position=target))
        lowest = min(lowest, float(-x[:, S.Z].max()))
    assert np.linalg.norm(x[:, S.POSITION] - target, axis=1).max() < 0.05
    assert np.abs(x[:, [S.PHI, S.THETA]]).max() < 0.05
    assert lowest > 0.5


# ------------------------------------------------------------------------ thrust curve
L2F_CURVE = (0.00352526, 0.01437313, 0.09223048)  # [L2F] crazyflie.h thrust constants, N
CURVED = QuadrotorParams.from_yaml("crazyflie2").replace(thrust_curve_N=L2F_CURVE)


def test_thrust_curve_rotor_action_commands_the_normalized_motor_command():
    from quadgym.dynamics.motor import hover_normalized_command, rotor_thrust_N
    from quadgym.tasks.actions import RotorAction

    act = RotorAction(CURVED)
    u_hover = hover_normalized_command(CURVED)
    assert rotor_thrust_N(u_hover, CURVED) == pytest.approx(CURVED.hover_thrust_N / 4, rel=1e-12)
    a = np.linspace(-1.0, 1.0, 21)[None].repeat(4, axis=0)
    cmd = act.command(a)
    u = np.clip(u_hover + (1.0 - u_hover) * a, 0.0, 1.0)
    # the steady rotor thrust of each command is the curve's thrust of its u
    steady = CURVED.k_f_N_s2 * (CURVED.motor_gain * cmd) ** 2
    np.testing.assert_allclose(steady, rotor_thrust_N(u, CURVED), rtol=1e-12)
    np.testing.assert_allclose(
        act.command(np.zeros((4, 1))), CURVED.omega_hover_cmd_rad_s, rtol=1e-12
    )
    inside = a[:, 1:]  # u > 0 there: the inverse is exact
    np.testing.assert_allclose(act.action(act.command(inside).T).T, inside, atol=1e-12)
    assert act.describe()["thrust_curve_N"] == list(L2F_CURVE)


@pytest.mark.parametrize(
    ("curve", "match"),
    [
        ((0.0, -0.01, 0.1), r"^thrust_curve_N must be three finite coefficients >= 0"),
        ((0.0, 0.01, 0.03), r"^thrust_curve_N gives 0\.04 N per rotor at full command: it must "),
        ((0.0, 0.1, 0.2), r"not exceed .* the thrust at omega_cmd_max_rad_s$"),
    ],
)
def test_bad_thrust_curve_names_the_field(curve, match):
    with pytest.raises(ConfigError, match=match):
        CURVED.replace(thrust_curve_N=curve)
