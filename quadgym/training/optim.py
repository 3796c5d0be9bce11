"""torch's Adam without the ``torch._dynamo`` import its decorators make on first use.

``torch.optim.Optimizer`` wraps ``add_param_group`` (called by ``__init__``), ``zero_grad``,
``state_dict`` and ``load_state_dict`` in ``torch._disable_dynamo``, and ``Adam.step`` in
``_use_grad_for_differentiable``; both import ``torch._dynamo`` on their first call, so the
first optimizer built imports the compiler stack: 1.4-2.4 s of a 30 s hover training on this
2-core machine (docs/results.md "Training speed"), for a run that never compiles anything.
:class:`EagerAdam` calls the undecorated methods (``functools.wraps`` keeps each as
``__wrapped__``) and sets the grad mode the way ``_use_grad_for_differentiable`` does: the
same update, bit for bit (tests/test_train.py). Where a torch version decorates a method
differently, the method is taken as torch has it.
"""

from __future__ import annotations

import torch
from torch.optim import Adam, Optimizer


def _undecorated(method):
    """``method`` without its outermost ``functools.wraps`` decorator, if it has one."""
    return getattr(method, "__wrapped__", method)


_ADD_PARAM_GROUP = _undecorated(Optimizer.add_param_group)
_ZERO_GRAD = _undecorated(Optimizer.zero_grad)
_STATE_DICT = _undecorated(Optimizer.state_dict)
_LOAD_STATE_DICT = _undecorated(Optimizer.load_state_dict)
_ADAM_STEP = _undecorated(Adam.step)


class EagerAdam(Adam):
    """:class:`torch.optim.Adam` that never imports ``torch._dynamo`` (module docstring)."""

    def add_param_group(self, param_group) -> None:
        """As :meth:`torch.optim.Optimizer.add_param_group`."""
        _ADD_PARAM_GROUP(self, param_group)

    def zero_grad(self, set_to_none: bool = True) -> None:
        """As :meth:`torch.optim.Optimizer.zero_grad`."""
        _ZERO_GRAD(self, set_to_none)

    def state_dict(self):
        """As :meth:`torch.optim.Optimizer.state_dict`."""
        return _STATE_DICT(self)

    def load_state_dict(self, state_dict) -> None:
        """As :meth:`torch.optim.Optimizer.load_state_dict`."""
        _LOAD_STATE_DICT(self, state_dict)

    def step(self, closure=None):
        """As :meth:`torch.optim.Adam.step`: under ``no_grad`` unless ``differentiable``."""
        previous = torch.is_grad_enabled()
        try:
            torch.set_grad_enabled(self.defaults["differentiable"])
            return _ADAM_STEP(self, closure)
        finally:
            torch.set_grad_enabled(previous)


__all__ = ["EagerAdam"]
