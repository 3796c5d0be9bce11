"""The ``-surveyed`` race baselines (quadgym/evaluation/race_baselines.py): at level 2 they
plan and localize on each env's track as its episode moved it, where the others keep the
nominal track."""

import numpy as np

from quadgym.dynamics import state as S
from quadgym.envs import QuadVectorEnv
from quadgym.evaluation.baselines import make_controller_agents
from quadgym.geometry import TrackBatch, load_track


def level2_env(n=4):
    race = {"track": "loop4", "level": 2, "observation_frame": "body"}
    env = QuadVectorEnv(n, task="race", race=race, randomization={"mass": 0.05})
    obs, _ = env.reset(seed=2)
    return env, obs


def test_a_batch_row_is_its_track_again():
    """``TrackBatch.track`` inverts ``TrackBatch.stack`` row by row (a box track too)."""
    track = load_track("technical")
    assert TrackBatch.from_track(track, 2).track(1, track) == track
    env, _ = level2_env()
    batch = env.task_core.tracks(env.task_state.task_fields)
    nominal = env.task_core.world.track
    again = TrackBatch.stack([batch.track(i, nominal) for i in range(batch.num_envs)])
    for name in ("gate_center_m", "gate_yaw_rad", "pole_xy_m", "gate_half_opening_m"):
        np.testing.assert_array_equal(getattr(again, name), getattr(batch, name))
    assert np.abs(batch.gate_center_m - TrackBatch.from_track(nominal).gate_center_m).max() > 0.05


def test_surveyed_agents_localize_on_the_moved_gates_and_plan_through_them():
    """From the body-frame gates, the surveyed agent's world state is the true one (float32
    rounding) along its flight on a perturbed track, the nominal agent's is off by the
    gates' moves; each env's plan passes through its own moved gate centres."""
    env, obs = level2_env()
    surveyed, nominal = make_controller_agents(["minsnap-lqr-surveyed", "minsnap-lqr"], env.params)
    for agent in (surveyed, nominal):
        agent.check(env)
        agent.reset(env)
    batch = env.task_core.tracks(env.task_state.task_fields)
    for i, (plan, rows) in enumerate(surveyed.groups):
        assert list(rows) == [i]
        at_gates = plan.trajectory.reference(plan.gate_times_s)["position"]
        laps = np.tile(batch.gate_center_m[i], (batch.laps, 1))  # every gate of every lap
        np.testing.assert_allclose(at_gates, laps, atol=1e-9)
    off = 0.0
    for _ in range(150):
        seen, true = surveyed.world_state(obs, env), env.state
        np.testing.assert_allclose(seen[:, :12], true[:, :12], atol=2e-4)
        off = max(off, np.abs(nominal.world_state(obs, env)[:, S.POSITION] - true[:, :3]).max())
        obs = env.step(surveyed.act(obs, env))[0]
    assert off > 0.02
    env.close()
