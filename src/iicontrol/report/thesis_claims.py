"""The thesis's claims that the report checks (verdict rules in :mod:`.claims`).

Each claim names the metric, the runs at the thesis's tuning and the candidate names of
the runs at its other tunings, and, for claims phrased as "accurately" or "acceptably", the
bound we read into the words. The tunings:

- *thesis*: the gains the thesis uses (docs/model.md, Pinned defaults);
- *matched*: the compared controllers given the same error dynamics (``<variant>-matched``,
  scenario ``<scenario>-matched``, or the chapter 8 ``matched`` variant). Chapter 5:
  ``backstepping-matched`` with ``Γ1 = 14 − √37``, ``Γ2 = 14 + √37``, whose small-angle error
  system ``(Z̄1, Z2)`` has the I&I poles −8, −20 (``s² + (Γ1 + Γ2) s + Γ1Γ2 + 1 = (s + 8)(s + 20)``,
  docs/model.md, Command-filtered backstepping); chapter 6: the Luenberger observer at the I&I
  error-decay rate; chapter 7: the L1 reference system with the I&I poles; chapter 8: the I&I
  target equal to the L1 reference system;
- *each tuned* (chapters 5 to 7): every controller tuned on its own (``<variant>-tuned`` or
  ``<scenario>-tuned``); not run until those variants exist. It is checked by the same tuning at twice
  the budget (``<scenario>-tuned-2x``, built from ``tuning.json`` by :mod:`.each_tuned`), which the
  report shows beside it and which does not enter the verdict.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from .claim_types import EACH_TUNED, EACH_TUNED_DOUBLED, MATCHED, SUFFIXES, THESIS, Claim, Ref, RunTuning, Tuning


def _renamed(refs: Sequence[Ref], label: str) -> tuple[Ref, ...]:
    """Candidate names of the runs of tuning ``label``: ``<variant>-<suffix>``, then ``<scenario>-<suffix>``."""
    suffix = SUFFIXES[label]
    out: list[Ref] = []
    for scn, var in refs:
        out += [(scn, f"{var}-{suffix}"), (f"{scn}-{suffix}", var)]
    return tuple(out)


def _tunings(scn: str, claimed: Sequence[str], versus: Sequence[str], labels: Sequence[str]) -> tuple[Tuning, ...]:
    """Return the thesis tuning of ``claimed`` vs ``versus`` in scenario ``scn``, then one tuning per label."""
    a, b = [(scn, v) for v in claimed], [(scn, v) for v in versus]
    return (Tuning(THESIS, tuple(a), tuple(b)), *(Tuning(lab, _renamed(a, lab), _renamed(b, lab)) for lab in labels))


def _pair(scn: str, claimed: Sequence[str], versus: Sequence[str]) -> tuple[Tuning, ...]:
    """Thesis, matched and each-tuned tunings (chapters 5 to 7), then the each-tuned doubled-budget check."""
    return _tunings(scn, claimed, versus, (MATCHED, EACH_TUNED, EACH_TUNED_DOUBLED))


def _run_tunings(runs: Sequence[Sequence[Ref]], labels: Sequence[str]) -> tuple[RunTuning, ...]:
    """Further tunings of a bound claim's runs."""
    return tuple(RunTuning(lab, tuple(_renamed(group, lab) for group in runs)) for lab in labels)


def _drilling_claims() -> list[Claim]:
    claims: list[Claim] = []
    what = (
        ("energy", "effort_F_pad", "I&I adaptive control consumes less energy than L1 adaptive control"),
        ("tracking", "H_err_max_150_200", "I&I adaptive control tracks the reference better than L1"),
        ("magnitude", "F_pad_max", "The I&I adaptive control signal is smaller than the L1 one"),
    )
    for key, metric, text in what:
        for case in (1, 2, 3):
            ii, l1 = f"ch8-ii-case{case}", f"ch8-l1-case{case}"
            thesis = Tuning("thesis", ((ii, "ii-adaptive"),), ((l1, "l1-adaptive"),))
            matched = Tuning(
                "matched",
                ((ii, "matched"), (ii, "ii-adaptive-matched")),
                ((l1, "l1-adaptive-matched"), (l1, "matched")),
            )
            claims.append(
                Claim(
                    id=f"ch8-{key}-case{case}",
                    text=f"{text} (case {case})",
                    thesis="8.4 (Figs 8.2-8.8), 8.5",
                    metric=metric,
                    tunings=(thesis, matched),
                    note="matched tuning: the I&I target equals the L1 reference system (K = a_m)",
                )
            )
    claims.append(
        Claim(
            id="ch8-l1-condition",
            text="The L1-norm condition (8.35) holds (thesis value 9.0181e-17 < 1)",
            thesis="8.4, eq. (8.35)",
            metric="l1_condition",
            kind="bound",
            runs=((("ch8-l1-nominal", "l1-adaptive"),),),
            bound=1.0,
            note=(
                "condition (8.29) as docs/model.md (Drilling condition) defines it; the printed value is "
                "implausible (erratum (8.35), docs/errata.md)"
            ),
        )
    )
    return claims


def builtin_claims() -> list[Claim]:
    """Return the thesis's claims that the report checks, in chapter order."""
    observer_ii = ("ii-observer", "ii", "ii-ii")
    nominal = ((("ch5-nominal", "ii"),), (("ch5-nominal", "backstepping"),))
    observer = (tuple(("ch6-observers", v) for v in observer_ii),)
    adaptive = ((("ch7-adaptive", "ii-adaptive"),), (("ch7-adaptive", "l1-adaptive"),))
    return [
        Claim(
            id="ch5-nominal-accuracy",
            text="Under nominal parameters both controllers track the helix accurately",
            thesis="5.4.1, Figs 5.2-5.7",
            metric="pos_err_max_20_30",
            kind="bound",
            runs=nominal,
            run_tunings=_run_tunings(nominal, (MATCHED, EACH_TUNED, EACH_TUNED_DOUBLED)),
            bound=0.01,
            note="'accurately' read as a maximum position error below 1 cm over t in [20, 30] s",
        ),
        Claim(
            id="ch5-chattering",
            text="The I&I control inputs have less chattering than backstepping's",
            thesis="5.4.1, Figs 5.8-5.9",
            metric="tv_tau",
            tunings=_pair("ch5-nominal", ("ii",), ("backstepping",)),
            note="chattering measured as the total variation of the torque, sum of |Δτ|",
        ),
        Claim(
            id="ch5-uncertain-below",
            text="Near backstepping's instability point, I&I performs better than backstepping",
            thesis="5.4.2, Figs 5.10-5.17",
            metric="pos_err_rms",
            tunings=_pair("ch5-uncertain-below", ("ii",), ("backstepping",)),
        ),
        Claim(
            id="ch5-uncertain-above",
            text="Beyond that point backstepping becomes unstable while I&I stays stable",
            thesis="5.4.2, Figs 5.18-5.19",
            metric="status",
            kind="stability",
            tunings=_pair("ch5-uncertain-above", ("ii",), ("backstepping",)),
        ),
        Claim(
            id="ch5-robustness",
            text="The robustness of I&I control is better than that of backstepping (larger tolerated A)",
            thesis="5.4.2, 5.5",
            metric="smallest_unstable_A_at_m1",
            better="higher",
            tunings=_pair("ch5-stability-map", ("ii",), ("backstepping",)),
            null_value=math.inf,
            note=(
                "smallest relative amplitude of k_r(t), I_R(t) at the default frequencies at which the "
                "controller is not stable (docs/model.md, Stability criterion and A*); inf: stable up to the "
                "largest amplitude of the map"
            ),
        ),
        Claim(
            id="ch5-robustness-region",
            text="I&I is stable over a larger (amplitude, frequency) region of uncertainty than backstepping",
            thesis="5.4.2, 5.5 (beyond the thesis: stability map)",
            metric="stable",
            better="higher",
            tunings=_pair("ch5-stability-map", ("ii",), ("backstepping",)),
            note=(
                "number of stable points of the amplitude x frequency grid (docs/model.md, Stability criterion "
                "and A*)"
            ),
        ),
        Claim(
            id="ch6-variance",
            text="The I&I observer's estimation-error variance is much smaller than the Luenberger one's",
            thesis="6.4, Fig. 6.5; 9.2",
            metric="vel_est_err_std",
            tunings=_pair("ch6-observers", observer_ii, ("luenberger",)),
            replaced_by=("ch6-observer-variance",),
            note="standard deviation of the velocity-estimation error over t >= 5 s, mean of the three axes",
        ),
        Claim(
            id="ch6-mean",
            text="The I&I observer's estimation error has zero mean",
            thesis="6.4, Fig. 6.4",
            metric="vel_est_err_mean",
            kind="bound",
            runs=observer,
            run_tunings=_run_tunings(observer, (EACH_TUNED, EACH_TUNED_DOUBLED)),
            bound=0.01,
            aggregate="maxabs",
            note=(
                "'zero mean' read as |mean| below 0.01 m/s on every axis over t >= 5 s; the matched tuning "
                "changes only the Luenberger observer, so this claim has no matched run"
            ),
        ),
        Claim(
            id="ch7-smoothness",
            text="L1 adaptive control produces a smoother control signal than I&I adaptive control",
            thesis="7.3, Fig. 7.11; 7.4",
            metric="tv_tau",
            tunings=_pair("ch7-adaptive", ("l1-adaptive",), ("ii-adaptive",)),
            replaced_by=("ch7-l1-smoother",),
            note="smoothness measured as the total variation of the torque, sum of |Δτ|",
        ),
        Claim(
            id="ch7-tracking",
            text="Both adaptive controllers show acceptable trajectory tracking",
            thesis="7.3-7.4, Figs 7.3-7.10",
            metric="pos_err_max_20_30",
            kind="bound",
            runs=adaptive,
            run_tunings=_run_tunings(adaptive, (MATCHED, EACH_TUNED, EACH_TUNED_DOUBLED)),
            bound=0.05,
            note="'acceptable' read as a maximum position error below 5 cm over t in [20, 30] s",
        ),
        *_drilling_claims(),
    ]
