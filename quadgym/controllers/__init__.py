"""Baseline controllers (LQR; MODEL.md "Linear model at hover")."""

from quadgym.controllers.lqr import (
    DESIGNS,
    LQRConfig,
    LQRController,
    design_lqr,
    discretize_zoh,
    load_lqr_config,
    lqr_gain,
    wrap_angle,
)

__all__ = [
    "DESIGNS",
    "LQRConfig",
    "LQRController",
    "design_lqr",
    "discretize_zoh",
    "load_lqr_config",
    "lqr_gain",
    "wrap_angle",
]
