"""Pure-NumPy quadrotor physics: parameters, state layout, equations, integrators, mixer.

No gymnasium here and no hidden state; randomness is always passed in.
"""

from quadgym.dynamics.integrate import INTEGRATORS, QuadrotorDynamics, step
from quadgym.dynamics.mixer import (
    inverse_mix,
    inverse_mixer_matrix,
    mix,
    mixer_matrix,
    wrench_to_rotor_command,
)
from quadgym.dynamics.model import Coefficients, rhs_full, rhs_simplified
from quadgym.dynamics.params import QuadrotorParams
from quadgym.dynamics.state import STATE_DIM, STATE_NAMES, hover_state

__all__ = [
    "INTEGRATORS",
    "STATE_DIM",
    "STATE_NAMES",
    "Coefficients",
    "QuadrotorDynamics",
    "QuadrotorParams",
    "hover_state",
    "inverse_mix",
    "inverse_mixer_matrix",
    "mix",
    "mixer_matrix",
    "rhs_full",
    "rhs_simplified",
    "step",
    "wrench_to_rotor_command",
]
