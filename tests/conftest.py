"""Shared fixtures of the whole test suite (keep minimal: subfolders add their own conftest files)."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import pytest

if TYPE_CHECKING:
    from iicontrol.quadrotor.config import QuadrotorConfig


def short_config(duration: float = 2.0, **dotted: Any) -> QuadrotorConfig:
    """A validated quadrotor config with the pinned defaults, ``sim.duration = duration`` and dotted overrides.

    Keys use dots or double underscores: ``short_config(3.0, **{"inner.mu": 10})`` or ``inner__mu=10``.
    """
    from iicontrol.api import make_config  # here, so that collecting the suite does not import the engine

    overrides = {k.replace("__", "."): v for k, v in dotted.items()}
    overrides.setdefault("sim.duration", duration)
    return make_config(**overrides)


@pytest.fixture
def make_short_config() -> Callable[..., QuadrotorConfig]:
    """Factory fixture returning :func:`short_config` (pinned defaults, 2 s, dotted overrides)."""
    return short_config
