"""Wind layer: a mean wind with Ornstein-Uhlenbeck gusts or Dryden turbulence, for any task.

The models are :mod:`quadgym.disturbances.wind` and :mod:`quadgym.disturbances.dryden`
(pure, batched); this layer draws them at reset and advances them each step, keeping their
state in ``TaskState.air_mean``, ``gust``, ``turbulence`` and the body-frame ``disturbance``
the physics applies in the next step (docs/dryden.md, the env docstring "Wind").
"""

from __future__ import annotations

import numpy as np

from quadgym.disturbances import wind
from quadgym.dynamics import state as S
from quadgym.tasks.config import TaskConfig
from quadgym.tasks.core import rotation_rows, velocity_world


class WindLayer:
    """The ``wind`` section of a task (built only when ``wind.enabled``)."""

    def __init__(self, cfg: TaskConfig) -> None:
        self.cfg, self.dt = cfg.wind, cfg.dt
        self.spread_m_s = cfg.randomization.wind_speed_m_s
        self.dryden = wind.dryden_params(cfg.wind)
        self.gust_ab = wind.gust_coefficients(cfg.dt, cfg.wind) if self.dryden is None else None

    @classmethod
    def build(cls, cfg: TaskConfig) -> WindLayer | None:
        """The layer, or None when the wind is off."""
        return cls(cfg) if cfg.wind.enabled else None

    def initial(self, rng: np.random.Generator, x: np.ndarray, simplified: bool) -> dict:
        """Wind fields of new episodes at start states ``x`` ``(16, n)``: the first step feels
        this episode's wind, not the last one's."""
        n = x.shape[1]
        air_mean = wind.sample_mean_wind(rng, n, self.cfg, self.spread_m_s)
        turbulence = None
        if self.dryden is None:
            gust = wind.sample_gust(rng, n, self.cfg)
        else:
            turbulence, gust = wind.sample_turbulence(rng, air_mean, self.dryden)
        rot = rotation_rows(x[S.EULER])
        air = [a + g for a, g in zip(air_mean, gust)]
        vel = velocity_world(x, rot, simplified)
        d = np.array(wind.wind_disturbance(air, vel, rot, self.cfg.force_per_speed_N_s_m))
        return {"air_mean": air_mean, "gust": gust, "disturbance": d, "turbulence": turbulence}

    def advance(self, s, rot, vel, rng: np.random.Generator) -> dict:
        """Gust / turbulence one step on and the disturbance of the next step."""
        k = self.cfg.force_per_speed_N_s_m
        if self.gust_ab is not None:
            noise = rng.standard_normal((3, s.num_envs))
            gust = np.array(wind.advance_gust(s.gust, noise, *self.gust_ab))
            air = [am + g for am, g in zip(s.air_mean, gust)]
            d = np.array(wind.wind_disturbance(air, vel, rot, k))
            return {"gust": gust, "disturbance": d}
        turbulence, gust, rates = wind.advance_turbulence(
            s.turbulence, s.air_mean, rng, self.dt, self.dryden
        )
        air = [am + g for am, g in zip(s.air_mean, gust)]
        d = wind.wind_disturbance(air, vel, rot, k)
        if rates is not None:
            d = wind.add_wind_moment(d, rates, rot, self.cfg.moment_per_rate_Nm_s_rad)
        return {"gust": gust, "disturbance": np.array(d), "turbulence": turbulence}
