"""Model-based baselines as agents: a registry of controllers by ``--controller`` name.

A controller (``quadgym.controllers``) maps ``act(state (N, 16), target_position (N, 3) |
None, target_yaw (N,) | None) -> omega_cmd (N, 4)`` rad/s and may keep internal state (an
integrator) that ``reset(mask)`` clears. :class:`ControllerAgent` wraps one for the rollout:

* ``observes="observation"`` (the default agents): the controller gets the state decoded
  from the agent's observation by the task's observation layout
  (``env.observation_layout.decode_state``: position relative to the current target, so the
  target is the origin); with ``observation.imu`` it sees the same estimates as a policy.
* ``observes="true_state"`` (an oracle, ``-oracle`` in the name): ``env.state`` and
  ``env.target``, what a state-feedback design assumes.
* ``-ff`` (track task): the controller also gets the reference velocity and acceleration
  decoded from the observation (``decode_reference``) as flatness feedforward
  (:mod:`quadgym.controllers.feedforward`); zero on hover/waypoint, where it is the plain one.

:data:`CONTROLLERS` maps a name to a :class:`ControllerSpec`; adding a baseline is one line.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from quadgym.controllers.avoidance import OrcaConfig, OrcaReference
from quadgym.controllers.feedforward import FeedforwardController
from quadgym.controllers.lqi import LQIController
from quadgym.controllers.lqr import LQRController
from quadgym.controllers.mpc import MPCController
from quadgym.controllers.pid import PIDController
from quadgym.dynamics import QuadrotorParams
from quadgym.evaluation.agents import Agent
from quadgym.evaluation.race_baselines import MinSnapRaceAgent

OBSERVES = ("observation", "true_state")
ORACLE_SUFFIX = "-oracle"
RETUNE_SUFFIX = "-retune-oracle"

# factory(design params, options) -> controller; options: {"lqr_config": path | None,
# "dt": control period s}
Factory = Callable[[QuadrotorParams, dict[str, Any]], Any]


@dataclass(frozen=True)
class ControllerSpec:
    """How to build one baseline: ``factory(params, options)`` and what it observes."""

    factory: Factory
    observes: str = "observation"
    model_based: bool = True  # designed on a vehicle model (so ``--retune`` applies)
    agent: Callable | None = None  # agent(controller, name, params): a task's own agent


def _lqr(design: str) -> Factory:
    return lambda params, options: LQRController.from_config(
        params, design=design, config_path=options.get("lqr_config")
    )


def _feedforward(inner: Factory) -> Factory:
    """``inner`` with flatness feedforward of the decoded reference (``-ff`` names)."""
    return lambda params, options: FeedforwardController(inner(params, options), params)


def _lqi_ff(params: QuadrotorParams, options: dict[str, Any]) -> FeedforwardController:
    return FeedforwardController(_lqi(params, options), params)


def _lqi(params: QuadrotorParams, options: dict[str, Any]) -> LQIController:
    return LQIController.from_config(params, options.get("dt", 0.02))


def _pid(params: QuadrotorParams, options: dict[str, Any]) -> PIDController:
    return PIDController.from_config(params, options.get("dt", 0.02))


def _pid_fleet(avoid: bool) -> Factory:
    """The PID on each drone's straight line to its goal, shaped by ORCA (fleet tasks)."""
    return lambda params, options: OrcaReference(
        _pid(params, options), OrcaConfig(), options.get("dt", 0.02), avoid=avoid
    )


def _mpc(params: QuadrotorParams, options: dict[str, Any]) -> MPCController:
    return MPCController.from_config(params, options["dt"])


def race_agent(tilt_rad: float, horizon: str | None = None, surveyed: bool = False) -> Callable:
    """The race agent around a tracker: the plan's tilt limit; ``horizon="mpc"``: the MPC's
    horizon steps; ``surveyed``: it knows the level-2 moves (docs/racing.md "Race
    baselines")."""

    def make(controller, name: str, params: QuadrotorParams):
        steps = controller.horizon if horizon == "mpc" else None
        return MinSnapRaceAgent(controller, name, params, tilt_rad, steps, surveyed)

    return make


CONTROLLERS: dict[str, ControllerSpec] = {
    "lqr-rigid": ControllerSpec(_lqr("rigid_body")),
    "lqr-lag": ControllerSpec(_lqr("lag_aware")),
    "lqr-rigid-oracle": ControllerSpec(_lqr("rigid_body"), observes="true_state"),
    "lqr-lag-oracle": ControllerSpec(_lqr("lag_aware"), observes="true_state"),
    "lqr-rigid-ff": ControllerSpec(_feedforward(_lqr("rigid_body"))),
    "lqr-lag-ff": ControllerSpec(_feedforward(_lqr("lag_aware"))),
    "lqi-ff": ControllerSpec(_lqi_ff),
    "lqi": ControllerSpec(_lqi),
    "pid": ControllerSpec(_pid),
    "lqi-oracle": ControllerSpec(_lqi, observes="true_state"),
    "pid-oracle": ControllerSpec(_pid, observes="true_state"),
    "mpc": ControllerSpec(_mpc),
    "pid-orca": ControllerSpec(_pid_fleet(avoid=True)),  # fleets: ORCA on the neighbours term
    "pid-line": ControllerSpec(_pid_fleet(avoid=False)),  # fleets: the straight line alone
    # race: the min-snap plan through the env's track, tracked (quadgym.evaluation.race_baselines)
    "minsnap-lqr": ControllerSpec(_feedforward(_lqr("lag_aware")), agent=race_agent(0.25)),
    "minsnap-lqi": ControllerSpec(_lqi_ff, agent=race_agent(0.25)),
    "minsnap-mpc": ControllerSpec(_mpc, agent=race_agent(0.35, "mpc")),
    # ... on each episode's track as a level-2 perturbation moved it
    "minsnap-lqr-surveyed": ControllerSpec(
        _feedforward(_lqr("lag_aware")), agent=race_agent(0.25, surveyed=True)
    ),
    "minsnap-lqi-surveyed": ControllerSpec(_lqi_ff, agent=race_agent(0.25, surveyed=True)),
    "minsnap-mpc-surveyed": ControllerSpec(_mpc, agent=race_agent(0.35, "mpc", surveyed=True)),
}
GROUPS: dict[str, tuple[str, ...]] = {"lqr": ("lqr-rigid", "lqr-lag")}
GROUPS["lqr-ff"] = ("lqr-rigid-ff", "lqr-lag-ff")


def controller_names() -> list[str]:
    """Every accepted ``--controller`` value (groups first)."""
    return [*GROUPS, *CONTROLLERS]


def expand_controllers(names) -> list[str]:
    """Groups expanded, duplicates dropped, order kept; ValueError on an unknown name."""
    out: list[str] = []
    for name in names:
        if name not in GROUPS and name not in CONTROLLERS:
            raise ValueError(f"unknown controller {name!r}; allowed: {controller_names()}")
        out += GROUPS.get(name, (name,))
    return list(dict.fromkeys(out))


def control_period(controller) -> float | None:
    """The ``dt`` a controller (or the one it wraps, ``.controller``) integrates with."""
    while controller is not None:
        dt = getattr(controller, "dt", None)
        if dt is not None:
            return float(dt)
        controller = getattr(controller, "controller", None)
    return None


class ControllerAgent(Agent):
    """A controller acting on the decoded observation or (oracle) the true state.

    Args:
        controller: object with ``act(state, target_position, target_yaw)`` (rad/s) and
            optionally ``reset(mask)``.
        name: display name.
        observes: ``"observation"`` or ``"true_state"`` (module docstring).
        design_model: ``"nominal"`` or ``"cell_plant"`` (retuned on the simulated plant, an
            oracle); recorded in the results.
    """

    kind = "controller"

    def __init__(
        self, controller, name: str, observes: str = "observation", design_model: str = "nominal"
    ) -> None:
        if observes not in OBSERVES:
            raise ValueError(f"observes must be one of {OBSERVES}, got {observes!r}")
        self.controller = controller
        self.name = name
        self.observes = observes
        self.design_model = design_model

    @property
    def oracle(self) -> bool:
        """True when the agent uses knowledge a real controller lacks."""
        return self.observes == "true_state" or self.design_model != "nominal"

    def check(self, env) -> None:
        """A controller with integrators must run at the env's control period (also inside
        a wrapper such as the feedforward of ``lqi-ff``)."""
        dt = control_period(self.controller)
        if dt is not None and abs(dt - env.dt) > 1e-12:
            raise ValueError(
                f"controller {self.name!r} was built for dt = {dt} s but the env steps "
                f"{env.dt} s; build it with make_controller_agents(..., dt=env.dt)"
            )

    def reset(self, env) -> None:
        """Clear the controller's internal state (if it has any) for every env."""
        reset = getattr(self.controller, "reset", None)
        if reset is not None:
            reset(np.ones(env.num_envs, dtype=bool))

    def act(self, obs: np.ndarray, env) -> np.ndarray:
        """Rotor-speed commands of the controller, as actions in [-1, 1]."""
        if self.observes == "true_state":
            cmd = self.controller.act(env.state, env.target, None)
        else:
            state = env.observation_layout.decode_state(np.asarray(obs))
            origin = np.zeros((state.shape[0], 3))
            if getattr(self.controller, "uses_observation", False):  # ORCA on the neighbours
                layout = env.observation_layout
                cmd = self.controller.act(state, origin, None, observation=obs, layout=layout)
            elif getattr(self.controller, "uses_reference", False):  # feedforward (-ff)
                ref = env.observation_layout.decode_reference(np.asarray(obs))
                cmd = self.controller.act(state, origin, None, reference=ref)
            else:
                cmd = self.controller.act(state, origin, None)
        return env.rotor_command_to_action(cmd)


def make_controller_agents(
    names,
    params: QuadrotorParams,
    lqr_config: str | Path | None = None,
    retuned: bool = False,
    dt: float = 0.02,
) -> list[ControllerAgent]:
    """Agents for ``--controller`` names designed on ``params``; ``retuned=True`` marks a
    design on the cell's plant (an oracle: ``-retune-oracle`` in the name). ``dt`` is the
    control period (s) of the controllers with integrators (LQI, PID)."""
    options = {"lqr_config": lqr_config, "dt": dt}
    agents = []
    for name in expand_controllers(names):
        spec = CONTROLLERS[name]
        retune = retuned and spec.model_based
        if spec.agent is not None:  # a task's own agent (race: the min-snap plan)
            agents.append(spec.agent(spec.factory(params, options), name, params))
            continue
        agents.append(
            ControllerAgent(
                spec.factory(params, options),
                name + (RETUNE_SUFFIX if retune else ""),
                observes=spec.observes,
                design_model="cell_plant" if retune else "nominal",
            )
        )
    return agents
