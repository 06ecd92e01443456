"""Declarations of the blocks of a compiled closed loop: states, parameters, options, log columns.

A block (plant, reference, controller, observer, ...) declares beside its law what the
engine needs to know about it, as plain data:

* ``states``: the names of its states (hence its size), with unit and description;
* ``params``: its parameter record (:class:`Param`: name, unit, description, thesis
  reference, size, default, sign bound, choices);
* ``options``: integer options (:class:`Option`: which variant of the law runs);
* ``logs``: the columns it writes into a log row (:class:`Quantity`).

A block's compiled law reads its own parameters through a *view* that starts at the block
(python-control's ``InterconnectedSystem`` slices one joint state by each subsystem's own
size in the same way), with the integer offsets of :meth:`Block.param_offsets`. Nothing
is written by hand: a loop's layout (where each block starts in the joint state, the
parameter vector and the log row) is derived from the list of its blocks with
:func:`index`. The offsets are NamedTuples of ints, which numba freezes into compile-time
constants, so ``p[G.gamma]`` costs what ``p[3]`` costs.
"""

from __future__ import annotations

import collections
import keyword
from collections.abc import Iterable
from dataclasses import dataclass
from enum import IntEnum
from typing import Any, NamedTuple


class Quantity(NamedTuple):
    """A named physical quantity: a state, a log column or a metric.

    Attributes:
        name: Column or state name (a Python identifier).
        unit: SI unit (``""`` for dimensionless, ``"-"`` for a flag or count).
        description: One line.
        thesis_ref: Thesis equation or section it comes from (``"(5.31)"``), if any.

    """

    name: str
    unit: str
    description: str
    thesis_ref: str = ""


class Param(NamedTuple):
    """One entry of a block's parameter record.

    Attributes:
        name: Parameter name (a Python identifier; the configuration key where it has one).
        unit: SI unit.
        description: One line.
        thesis_ref: Thesis equation it appears in, if any.
        size: Number of floats (3 for a per-axis gain).
        default: Default value: a float, a tuple of ``size`` floats, or a choice.
        bound: ``"positive"`` (> 0 and finite), ``"nonnegative"`` (>= 0) or ``"any"``.
        choices: For a choice, the allowed names; the parameter vector holds the index.

    """

    name: str
    unit: str
    description: str
    thesis_ref: str = ""
    size: int = 1
    default: Any = 0.0
    bound: str = "any"
    choices: tuple[str, ...] = ()


class Option(NamedTuple):
    """An integer option of a block (which variant of its law runs), stored in the option vector.

    Attributes:
        name: Option name, unique within a loop.
        description: One line.
        choices: Names of the variants; the option vector holds the index. Empty for a
            plain integer (a seed, or one kind per plant parameter).
        size: Number of integers.

    """

    name: str
    description: str
    choices: tuple[str, ...] = ()
    size: int = 1


def index(typename: str, fields: Iterable[tuple[str, int]], start: int = 0) -> Any:
    """Start offset of each field laid out one after the other, as a NamedTuple instance.

    Args:
        typename: Name of the NamedTuple type (shown in reprs and numba types).
        fields: ``(name, size)`` pairs in order; names must be distinct identifiers.
        start: Offset of the first field.

    Returns:
        An instance whose attribute ``name`` is the start of that field; the total size is
        :func:`extent` of the same fields.

    Raises:
        ValueError: For a repeated name or one that is not an identifier.

    """
    names, offsets = [], []
    i = start
    for name, size in fields:
        if not name.isidentifier() or keyword.iskeyword(name):
            raise ValueError(f"{typename}: {name!r} is not an identifier")
        if name in names:
            raise ValueError(f"{typename}: {name!r} is declared twice")
        names.append(name)
        offsets.append(i)
        i += size
    return collections.namedtuple(typename, names)(*offsets)


def choice_names(enum: type[IntEnum]) -> tuple[str, ...]:
    """Return the configuration names of an option's variants in code order (``NON_FINITE`` -> ``"non-finite"``).

    Raises:
        ValueError: If the codes are not ``0, 1, …, n−1`` (the option vector holds the index).

    """
    members = sorted(enum, key=int)
    if [int(m) for m in members] != list(range(len(members))):
        raise ValueError(f"{enum.__name__}: codes must be 0, 1, ..., n-1")
    return tuple(m.name.lower().replace("_", "-") for m in members)


def extent(fields: Iterable[tuple[str, int]]) -> int:
    """Total size of fields laid out by :func:`index`."""
    return sum(size for _, size in fields)


@dataclass(frozen=True)
class Block:
    """Declaration of one part of a closed loop (see the module docstring).

    Attributes:
        name: Block name (an identifier; the key of its offsets in a loop layout).
        description: One line.
        states: Its states, in order.
        params: Its parameter record, in order.
        options: Its integer options.
        logs: The log columns it writes, in order.

    """

    name: str
    description: str
    states: tuple[Quantity, ...] = ()
    params: tuple[Param, ...] = ()
    options: tuple[Option, ...] = ()
    logs: tuple[Quantity, ...] = ()

    @property
    def n_states(self) -> int:
        """Number of states."""
        return len(self.states)

    @property
    def n_params(self) -> int:
        """Number of floats in the parameter record."""
        return extent((p.name, p.size) for p in self.params)

    @property
    def n_options(self) -> int:
        """Number of integers in the options."""
        return extent((o.name, o.size) for o in self.options)

    def param_offsets(self) -> Any:
        """Offset of each parameter within the block's own parameter view (NamedTuple)."""
        return index(f"{_camel(self.name)}Params", ((p.name, p.size) for p in self.params))

    def state_offsets(self) -> Any:
        """Offset of each state within the block's own state view (NamedTuple)."""
        return index(f"{_camel(self.name)}States", ((s.name, 1) for s in self.states))

    def param(self, name: str) -> Param:
        """Return the parameter record entry ``name`` (KeyError names the allowed ones)."""
        for p in self.params:
            if p.name == name:
                return p
        raise KeyError(f"{self.name}: no parameter {name!r}; has {', '.join(p.name for p in self.params)}")


def _camel(name: str) -> str:
    return "".join(part.capitalize() for part in name.split("_"))
