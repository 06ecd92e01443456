"""Shared fixtures of the whole test suite (keep minimal: subfolders add their own conftest files)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import pytest

from iicontrol.quadrotor.config import QuadrotorConfig, apply_overrides, validate_quadrotor


def short_config(duration: float = 2.0, **dotted: Any) -> QuadrotorConfig:
    """A validated quadrotor config with SPEC defaults, ``sim.duration = duration`` and dotted overrides.

    Keys use dots or double underscores: ``short_config(3.0, **{"inner.mu": 10})`` or ``inner__mu=10``.
    """
    overrides = {k.replace("__", "."): v for k, v in dotted.items()}
    overrides.setdefault("sim.duration", duration)
    return validate_quadrotor(apply_overrides({}, overrides))


@pytest.fixture
def make_short_config() -> Callable[..., QuadrotorConfig]:
    """Factory fixture returning :func:`short_config` (SPEC defaults, 2 s, dotted overrides)."""
    return short_config
