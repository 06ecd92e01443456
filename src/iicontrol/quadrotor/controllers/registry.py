"""The inner-loop controllers of the compiled engine: one row each, the only list there is.

Configuration validation (the allowed ``inner.controller`` names and the ``[inner]`` gains),
the compiled dispatch of the closed loop, the CLI's choices and the documentation all read
:data:`ROWS`. Adding a controller takes its own module (declarations and compiled hooks, see
:mod:`.interface` and docs/extending.md), one :class:`Controller` member and one row here.

The compiled dispatch (:data:`inner_output` and the other hooks) is generated from the rows: one
branch per row (``if code == row.code: row's hook``), compiled with every law inlined, so no hook
is called through a pointer and nothing is written per controller by hand.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum
from types import ModuleType

from numba import njit

from ...errors import ConfigError
from ...sim.blocks import Block, Option, Param, Quantity, index
from . import adaptive_ii, adaptive_l1, backstepping, euler_pid, ideal, ii, ii_literal
from .interface import ZERO3, ZERO_AUX


class Controller(IntEnum):
    """Code of each inner-loop controller in the integer options (codes 0, 1, …, n−1)."""

    IDEAL = 0
    II = 1
    II_LITERAL = 2
    BACKSTEPPING = 3
    II_ADAPTIVE = 4
    L1_ADAPTIVE = 5
    EULER_PID = 6


@dataclass(frozen=True)
class ControllerRow:
    """One inner-loop controller.

    Attributes:
        name: Name in configurations and on the command line (``inner.controller``).
        code: Its :class:`Controller` code.
        law: Its module: ``GAINS``, ``STATES``, ``LOGS`` and the compiled hooks of :mod:`.interface`.
        description: One line (with the thesis equations or docs/model.md section).
        gyroscopic: Whether the law cancels ``I_R (ν2 × e3) Ω`` (the engine adds the term with Ω
            from the fixed point of docs/model.md, Net rotor speed inside the controllers).
        exact_attitude: The attitude follows η2d exactly (the ideal inner loop: the engine freezes
            attitude and body rates and uses η2d as the attitude).
        true_columns: Extra output columns ``(new, source)`` copied from true-parameter columns, so
            that each estimate has a true value beside it.

    """

    name: str
    code: Controller
    law: ModuleType
    description: str
    gyroscopic: bool
    exact_attitude: bool = False
    true_columns: tuple[tuple[str, str], ...] = ()

    @property
    def gains(self) -> tuple[Param, ...]:
        """The gains record (``[inner]`` keys)."""
        return self.law.GAINS

    @property
    def states(self) -> tuple[Quantity, ...]:
        """The controller's states."""
        return self.law.STATES

    @property
    def n_states(self) -> int:
        """Number of controller states."""
        return len(self.law.STATES)

    @property
    def logs(self) -> tuple[Quantity, ...]:
        """Its log slots, in slot order."""
        return self.law.LOGS

    @property
    def log_names(self) -> tuple[str, ...]:
        """Names of its log slots."""
        return tuple(q.name for q in self.law.LOGS)

    def gain_offsets(self):
        """Offset of each gain within the controller's gains view (NamedTuple)."""
        return index(f"{self.code.name.title().replace('_', '')}Gains", ((p.name, p.size) for p in self.gains))

    @property
    def initial_state(self):
        """Its compiled initial-state rule ``initial_state(g, nom, xc, eta, nu, X1)``, or None (states start at 0)."""
        return getattr(self.law, "initial_state", None)


ROWS: tuple[ControllerRow, ...] = (
    ControllerRow("ii", Controller.II, ii, "I&I attitude law in Euler coordinates (corrected (5.18))", True),
    ControllerRow("ii-literal", Controller.II_LITERAL, ii_literal, "I&I law as printed, (5.10)-(5.18)", True),
    ControllerRow("backstepping", Controller.BACKSTEPPING, backstepping, "command-filtered backstepping (5.32)", True),
    ControllerRow("ideal", Controller.IDEAL, ideal, "ideal inner loop: η2 = η2d", False, exact_attitude=True),
    ControllerRow(
        "ii-adaptive", Controller.II_ADAPTIVE, adaptive_ii, "I&I adaptive law, drag and bias estimates (7.9)", True,
        true_columns=tuple((f"k_r_{a}_true", "k_r_true") for a in "pqr"),
    ),
    ControllerRow("l1-adaptive", Controller.L1_ADAPTIVE, adaptive_l1, "L1 adaptive law, (7.21)-(7.34)", False),
    ControllerRow("euler-pid", Controller.EULER_PID, euler_pid, "Euler-angle PID with computed torque", True),
)  # fmt: skip


def _check(rows: tuple[ControllerRow, ...]) -> dict[str, Param]:
    """Validate the rows; return every gain by name (a gain shared by rows must be declared alike)."""
    codes = sorted(int(r.code) for r in rows)
    if codes != list(range(len(rows))) or len({r.name for r in rows}) != len(rows):
        raise ValueError("controller registry: codes must be 0..n-1 and names distinct")
    gains: dict[str, Param] = {}
    for r in rows:
        for p in r.gains:
            if gains.setdefault(p.name, p) != p:
                raise ValueError(f"controller registry: gain {p.name!r} of {r.name} is declared twice, differently")
        for hook in ("output",):
            if not hasattr(r.law, hook):
                raise ValueError(f"controller registry: {r.name} has no {hook}()")
    return gains


_GAINS = _check(ROWS)
_BY_NAME = {r.name: r for r in ROWS}
_BY_CODE = sorted(ROWS, key=lambda r: int(r.code))

#: Size of the controller state block of the joint state (the largest controller state).
CTRL_SIZE = max(r.n_states for r in ROWS)
#: Size of the controller gains block of the parameter vector.
GAINS_SIZE = max(sum(p.size for p in r.gains) for r in ROWS)
#: Number of controller log slots.
LOG_SLOTS = max(len(r.logs) for r in ROWS)

#: The controller block of the closed loop: slots shared by whichever controller runs.
CONTROLLER = Block(
    "controller",
    "inner-loop attitude controller (registry row selected by the controller option)",
    states=tuple(Quantity(f"ctrl{i}", "", f"controller state slot {i} (see its row)") for i in range(CTRL_SIZE)),
    params=(Param("gains", "", "gains record of the selected controller (registry row)", size=GAINS_SIZE),),
    options=(Option("controller", "inner-loop controller", tuple(r.name for r in _BY_CODE)),),
    logs=tuple(Quantity(f"ctrl{i}", "", f"controller log slot {i} (see its row)") for i in range(LOG_SLOTS)),
)  # fmt: skip

# ------------------------------------------------------------------ compiled tables, indexed by code
#: Whether each controller (by code) cancels the gyroscopic torque (1.0) or not (0.0).
GYROSCOPIC = tuple(1.0 if r.gyroscopic else 0.0 for r in _BY_CODE)
#: Whether each controller (by code) is the ideal inner loop (attitude := η2d).
EXACT_ATTITUDE = tuple(r.exact_attitude for r in _BY_CODE)
#: Number of states of each controller (by code).
STATE_SIZES = tuple(r.n_states for r in _BY_CODE)
def controller_names() -> tuple[str, ...]:
    """Names of the inner-loop controllers (``inner.controller`` and ``--controller`` values)."""
    return tuple(r.name for r in ROWS)


def controller_row(name: str) -> ControllerRow:
    """Return the row of controller ``name``; ConfigError names the allowed ones."""
    try:
        return _BY_NAME[name]
    except KeyError:
        raise ConfigError(
            f"inner.controller: unknown controller {name!r}; allowed: {', '.join(controller_names())}"
        ) from None


def gain_records() -> dict[str, Param]:
    """Every controller gain by name, in registry order (the ``[inner]`` gain keys)."""
    return dict(_GAINS)


# ------------------------------------------------------------------ compiled dispatch
def _dispatch(name: str, args: str, hook: str, returns: bool, doc: str):
    """Compile ``name(code, args)``: one branch per row calling that row's ``hook`` (rows without it: none).

    The branches are generated from :data:`ROWS` (the source is kept in :data:`DISPATCH_SOURCE`),
    so that a new row needs no code here; each hook is inlined, so the dispatch costs one
    comparison per row and no call. ``output`` branches also zero the derivatives of the state
    slots their controller does not use.
    """
    namespace: dict[str, object] = {"ZERO3": ZERO3, "ZERO_AUX": ZERO_AUX}
    lines = [f"def {name}(code, {args}):"]
    rows = [r for r in ROWS if hasattr(r.law, hook)]  # rows without the optional hook do nothing
    for i, row in enumerate(rows):
        namespace[f"_{row.code.name.lower()}"] = getattr(row.law, hook)
        lines.append(f"    {'if' if i == 0 else 'elif'} code == {int(row.code)}:  # {row.name}")
        call = f"_{row.code.name.lower()}({args})"
        if hook == "output":
            lines.append(f"        out = {call}")
            if row.n_states < CTRL_SIZE:
                lines.append(f"        for i in range({row.n_states}, {CTRL_SIZE}):")
                lines.append("            dxc[i] = 0.0")
            lines.append("        return out")
        else:
            lines.append(f"        {'return ' if returns else ''}{call}")
    if returns:
        lines.append("    return ZERO3, ZERO_AUX")
    elif not rows:
        lines.append("    return")
    source = "\n".join(lines) + "\n"
    exec(compile(source, f"<iicontrol controller dispatch: {name}>", "exec"), namespace)  # noqa: S102
    function = namespace[name]
    function.__module__, function.__doc__ = __name__, doc
    DISPATCH_SOURCE[name] = source
    return njit(error_model="numpy", _nrt=False, inline="always")(function)


#: Source of each generated dispatch function (for reading and debugging).
DISPATCH_SOURCE: dict[str, str] = {}
inner_output = _dispatch(
    "inner_output", "g, nom, xc, dxc, att", "output", True,
    """``inner_output(code, g, nom, xc, dxc, att) -> (τ0, aux)``: controller ``code``'s ``output``.

    Returns the torque without the Ω term (N·m, 3-tuple) and the hooks' auxiliary values; zeroes
    the derivatives of the state slots the controller does not use.
    """,
)  # fmt: skip
inner_after_actuation = _dispatch(
    "inner_after_actuation", "g, nom, xc, dxc, att, aux, act", "after_actuation", False,
    """``inner_after_actuation(code, g, nom, xc, dxc, att, aux, act)``: its update that needs the applied command.""",
)  # fmt: skip
inner_log_slots = _dispatch(
    "inner_log_slots", "xc, aux, out", "log", False,
    """``inner_log_slots(code, xc, aux, out)``: controller ``code`` fills its log slots.""",
)  # fmt: skip
inner_initial_state = _dispatch(
    "inner_initial_state", "g, nom, xc, eta, nu, X1", "initial_state", False,
    """``inner_initial_state(code, g, nom, xc, eta, nu, X1)``: controller ``code``'s states at t = 0.""",
)  # fmt: skip


@njit(error_model="numpy", _nrt=False, inline="always")
def inner_log(code, xc, aux, out):
    """Zero the controller log slots ``out[0:LOG_SLOTS]`` and let controller ``code`` fill its own."""
    for i in range(LOG_SLOTS):
        out[i] = 0.0
    inner_log_slots(code, xc, aux, out)
