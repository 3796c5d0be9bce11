"""quadgym: a quadrotor reinforcement-learning gym.

``import quadgym`` registers ``quadgym/Hover-v0`` and ``quadgym/Waypoint-v0`` with Gymnasium;
the physics (``quadgym.dynamics``) needs neither Gymnasium nor an RL library.
"""

from quadgym.envs.registration import ENV_IDS, register_envs

__version__ = "0.1.0"
__all__ = ["ENV_IDS", "__version__", "register_envs"]

register_envs()
