"""``summary.md`` and the command line's metric tables carry the units of the quantity table."""

from __future__ import annotations

from pathlib import Path

from iicontrol.cli.common import print_summary
from iicontrol.report.claims import evaluate_claims
from iicontrol.report.collect import ScenarioOutput
from iicontrol.report.summary import summary_markdown, summary_rows


def _outputs() -> list[ScenarioOutput]:
    quad = ScenarioOutput(
        name="ch5-uncertain-above", path=Path("a"), meta={"plant": "quadrotor"}, chapter=5,
        metrics={"ii": {"status": "diverged", "diverged_at": 5.366, "pos_err_rms": 0.5, "tv_tau": 2.0},
                 "backstepping": {"status": "diverged", "diverged_at": 2.538, "pos_err_rms": 0.7, "tv_tau": 3.0}},
    )  # fmt: skip
    drill = ScenarioOutput(
        name="ch8-ii-case1", path=Path("b"), meta={"plant": "drilling"}, chapter=8,
        metrics={"ii-adaptive": {"status": "diverged", "diverged_at": 12.5, "effort_F_pad": 1.298e11}},
    )  # fmt: skip
    return [quad, drill]


def test_summary_markdown_headers_statuses_and_claims_carry_units():
    outputs = _outputs()
    text = summary_markdown(summary_rows(outputs), claims=evaluate_claims(outputs))
    header = next(line for line in text.splitlines() if line.startswith("| scenario | variant | status"))
    assert "pos_err_rms [m]" in header and "tv_tau [N m]" in header and "effort_F_pad [N^2 m]" in header
    assert "| ch5-uncertain-above | ii | diverged at 5.366 s |" in text  # time for the quadrotor ...
    assert "| ch8-ii-case1 | ii-adaptive | diverged at 12.5 m |" in text  # ... drilled distance for drilling
    row = next(line for line in text.splitlines() if line.startswith("| Beyond that point backstepping"))
    assert "**refuted**: refuted at thesis tuning; not run: matched tuning and each controller's own tuning" in row
    assert "ii: diverged at 5.366 s vs backstepping: diverged at 2.538 s (fails)" in row
    assert "Verdicts read only the tunings that were measured" in text


def test_printed_metric_tables_have_a_unit_column(capsys):
    print_summary({"variants": {"ii-adaptive": {"diverged_at": 12.5, "effort_F_pad": 2.0}}}, "t", plant="drilling")
    lines = capsys.readouterr().out.splitlines()
    assert "unit" in lines[2]
    cells = {line.split("│")[1].strip(): line.split("│")[2].strip() for line in lines if line.count("│") == 4}
    assert cells == {"diverged_at": "m", "effort_F_pad": "N^2 m"}
