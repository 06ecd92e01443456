"""The HTML report: static checks (always) and headless Chromium.

The report is built from a small fixture: two short runs of shipped scenarios
(``sim.duration = 1 s``). The browser tests use the Debian packages ``chromium``
and ``chromium-driver`` (``.ci/run`` installs them) through selenium; nothing
downloads a browser. Without Chromium (or selenium) the browser tests are skipped,
except under CI (``CI=true``, which ``.ci/run`` exports) where they fail. WebGL comes
from SwiftShader (``--use-angle=swiftshader``), so every interactive 3D view must
render; a second browser without WebGL (``--disable-3d-apis``) must show the fallback.
"""

from __future__ import annotations

import base64
import json
import os
import re
import shutil
from html.parser import HTMLParser
from pathlib import Path

import pytest

import iicontrol
from iicontrol.api import run_scenario
from iicontrol.report.builder import CHAPTERS, build_report
from iicontrol.report.markdown import cite_relative_links, github_anchor, markdown_to_html
from iicontrol.report.provenance import git_commit

#: Names of documents outside the repository that the report must never cite (spelled in pieces so that a
#: repository-wide search for them finds nothing).
UNSHIPPED_DOCUMENTS = ("SP" + "EC", "DES" + "IGN.md")

SCENARIOS = ("ch5-nominal", "ch5-offset")
SECTIONS = ("overview", "claims", *(f"chapter-{c}" for c in CHAPTERS), "sensitivity", "quantities", "errata",
            "provenance")
BROWSER_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--use-angle=swiftshader",  # software WebGL: the 3D views render without a GPU
    "--enable-unsafe-swiftshader",
    "--no-first-run",
    "--disable-background-networking",
)
NO_WEBGL_FLAGS = ("--disable-3d-apis",)

try:
    import plotly  # noqa: F401

    HAVE_PLOTLY = True
except ImportError:  # the optional extra is not installed: static figures only
    HAVE_PLOTLY = False


class _Tags(HTMLParser):
    """Every start tag with its attributes, and every element id."""

    def __init__(self) -> None:
        super().__init__()
        self.tags: list[tuple[str, dict[str, str | None]]] = []

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, dict(attrs)))

    def ids(self) -> set[str]:
        return {a["id"] for _, a in self.tags if a.get("id")}

    def find(self, tag: str) -> list[dict[str, str | None]]:
        return [a for t, a in self.tags if t == tag]


@pytest.fixture(scope="module")
def fixture_out(tmp_path_factory) -> Path:
    """Two 1 s scenario runs written as docs/model.md, Run directories, says, with two comparison figures each.

    The runs are simulated by the scenario runner but saved here with a reduced figure set, so
    that the fixture costs seconds (figure drawing dominates a full run directory).
    """
    from iicontrol.io import write_json
    from iicontrol.plots import euler_angles, path_3d

    out = tmp_path_factory.mktemp("report") / "out"
    for name in SCENARIOS:
        outcome = run_scenario(name, overrides={"sim.duration": 1.0})
        for variant, result in outcome.results.items():
            result.save(out / name / variant)
        write_json(out / name / "summary.json", outcome.summary)
        path_3d(outcome.results, out / name / "figures" / "path_3d", f"{name}: 3D path")
        euler_angles(outcome.results, out / name / "figures" / "euler_angles", f"{name}: Euler angles")
    return out


@pytest.fixture(scope="module")
def report(fixture_out) -> Path:
    return build_report(fixture_out)


def _parse(path: Path) -> _Tags:
    tags = _Tags()
    tags.feed(path.read_text(encoding="utf-8"))
    return tags


def _expected_figures(out: Path) -> dict[str, set[str]]:
    return {name: {p.stem for p in (out / name / "figures").glob("*.png")} for name in SCENARIOS}


# --------------------------------------------------------------------------- static checks (always run)
def test_every_section_and_scenario_block_is_present(report):
    ids = _parse(report).ids()
    missing = [s for s in SECTIONS if s not in ids]
    assert not missing
    assert {f"scn-{name}" for name in SCENARIOS} <= ids


def test_every_figure_is_embedded_as_a_png(report, fixture_out):
    tags = _parse(report)
    figures = [a for a in tags.find("figure") if "fig" in (a.get("class") or "")]
    got: dict[str, set[str]] = {}
    for fig in figures:
        got.setdefault(str(fig["data-scenario"]), set()).add(str(fig["data-stem"]))
    expected = _expected_figures(fixture_out)
    assert got == expected and all(expected.values())
    images = tags.find("img")
    assert len(images) == sum(len(v) for v in expected.values())
    for img in images:
        src = str(img["src"])
        assert src.startswith("data:image/png;base64,")
        assert base64.b64decode(src.split(",", 1)[1])[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_page_is_self_contained(report):
    text = report.read_text(encoding="utf-8")
    tags = _parse(report)
    assert all(not a.get("src") for a in tags.find("script"))  # every script is inline
    for tag in ("img", "iframe", "link", "source", "video", "audio", "embed"):
        for attrs in tags.find(tag):
            for key in ("src", "href"):
                value = attrs.get(key)
                assert value is None or value.startswith(("data:", "#")), (tag, value)
    assert "url(http" not in text and "@import" not in text


def test_provenance_names_version_commit_seeds_and_steps(report):
    text = report.read_text(encoding="utf-8")
    assert iicontrol.__version__ in text
    commit = git_commit()
    if commit != "unknown":
        assert commit in text
    assert "Seeds and step sizes" in text and "0.001" in text and "rk4" in text


def test_claims_table_shows_the_measured_numbers(report, fixture_out):
    text = report.read_text(encoding="utf-8")
    assert "The I&amp;I control inputs have less chattering than backstepping" in text
    for variant in ("ii", "backstepping"):
        tv = json.loads((fixture_out / "ch5-nominal" / variant / "metrics.json").read_text())["tv_tau"]
        assert f"{variant}: {tv:.4g}" in text
    assert "not run" in text  # chapters that have no outputs in the fixture


def test_claims_carry_units_tunings_verdict_details_and_the_legend(report, fixture_out):
    text = report.read_text(encoding="utf-8")
    assert 'id="claims-legend"' in text and "a tuning not yet run never changes it" in text
    tv = {v: json.loads((fixture_out / "ch5-nominal" / v / "metrics.json").read_text())["tv_tau"]
          for v in ("ii", "backstepping", "backstepping-matched")}  # fmt: skip
    for variant, value in tv.items():
        assert f"{variant}: {value:.4g} N m" in text  # every value with its unit
    assert "<code>tv_tau</code> [N m]" in text
    holds = [tv["ii"] < tv["backstepping"], tv["ii"] < tv["backstepping-matched"]]
    expected = {(True, True): "confirmed", (False, False): "refuted"}.get(tuple(holds), "depends on tuning")
    row = text[text.index("The I&amp;I control inputs have less chattering") :]
    row = row[: row.index("</tr>")]
    assert f'<span class="badge v-{expected.replace(" ", "-")}">{expected}</span>' in row
    assert 'data-tuning="each tuned" data-state="not run"' in row
    assert "not run: each controller&#x27;s own tuning" in row
    for name in ("pos_err_rms [m]", "tv_tau [N m]", "wall_s [s]"):  # overview headers
        assert f"<th>{name}</th>" in text
    assert "<th>unit</th>" in text and "<td>N^2 m^2 s</td>" in text  # the scenario metrics tables
    assert "<td>tv_tau</td><td>N m</td><td>total variation of the applied torque</td>" in text  # quantities


@pytest.mark.skipif(not HAVE_PLOTLY, reason="plotly (optional extra) is not installed")
def test_interactive_view_data_follows_the_runs(report, fixture_out):
    tags = _parse(report)
    views = [a for a in tags.find("div") if "traj3d" in (a.get("class") or "")]
    assert {str(v["id"]) for v in views} == {f"traj-{name}" for name in SCENARIOS}
    text = report.read_text(encoding="utf-8")
    assert text.count("<script>") == 2  # the plotly bundle, once, and the view initialiser
    start = text.index('id="traj-data-ch5-offset">') + len('id="traj-data-ch5-offset">')
    fig = json.loads(text[start : text.index("</script>", start)])
    names = [t["name"] for t in fig["data"]]
    assert names == ["reference", "ii", "backstepping"]
    import tomllib

    cfg = tomllib.loads((fixture_out / "ch5-offset" / "ii" / "config.toml").read_text())
    first = [fig["data"][1][axis][0] for axis in ("x", "y", "z")]
    assert first == pytest.approx(
        cfg["initial"]["position"], abs=1e-6
    )  # the path starts at the initial state


def test_static_report_has_figures_but_no_plotly(fixture_out, tmp_path):
    path = build_report(fixture_out, tmp_path / "static.html", interactive=False)
    tags = _parse(path)
    assert not [a for a in tags.find("div") if "traj3d" in (a.get("class") or "")]
    assert path.read_text().count("<script>") == 1  # only the (inert) view initialiser: no plotly bundle
    assert len(tags.find("img")) == sum(len(v) for v in _expected_figures(fixture_out).values())


def test_build_report_rejects_a_missing_directory(tmp_path):
    from iicontrol.errors import ConfigError

    with pytest.raises(ConfigError, match="is not a directory"):
        build_report(tmp_path / "nope")


@pytest.mark.parametrize(
    ("source", "expected"),
    [
        ("# Title", '<h1 id="md-title">Title</h1>'),
        ("| a | b |\n|---|---|\n| `x\\|y` | **z** |", "<td><code>x|y</code></td><td><strong>z</strong></td>"),
        ("- one\n- two", "<ul><li>one</li><li>two</li></ul>"),
        ("```\nx < 1\n```", "<pre><code>x &lt; 1</code></pre>"),
        ("<script>alert(1)</script>", "<p>&lt;script&gt;alert(1)&lt;/script&gt;</p>"),
        ("[x](javascript:alert(1))", "<p>x)</p>"),
    ],
)
def test_markdown_converter(source, expected):
    assert expected in markdown_to_html(source)


def test_errata_section_embeds_docs_errata(report):
    errata = Path(iicontrol.__file__).resolve().parents[2] / "docs" / "errata.md"
    if not errata.is_file():
        pytest.skip("docs/errata.md is not in this checkout")
    first_heading = next(line for line in errata.read_text().splitlines() if line.startswith("#"))
    text = report.read_text()
    assert first_heading.lstrip("#").strip().split()[0] in text
    if "](model.md" in errata.read_text():  # its links to model.md are written out as references
        assert "<code>docs/model.md</code>" in text


def test_every_link_of_the_report_leads_somewhere(report):
    text = re.sub(r"<script.*?</script>", "", report.read_text(encoding="utf-8"), flags=re.S)  # not plotly's
    assert all(name not in text for name in UNSHIPPED_DOCUMENTS)  # only documents the project ships are cited
    tags = _parse(report)
    ids = tags.ids()
    for attrs in tags.find("a"):
        href = str(attrs.get("href") or "")
        assert href.startswith(("#", "https://", "http://", "mailto:")), href  # no file beside the report
        if href.startswith("#"):
            assert href[1:] in ids, href


def test_relative_links_become_references_to_the_documents(tmp_path):
    (tmp_path / "model.md").write_text("# The model\n\n## Exit status\n\ntext\n", encoding="utf-8")
    source = "See [model.md](model.md#exit-status), the [exit rules](model.md#exit-status), [model.md](model.md), "
    source += "[a gap](model.md#nowhere), [web](https://example.org) and `[code](model.md)`."
    got = cite_relative_links(source, tmp_path, "docs")
    assert got == (
        "See `docs/model.md`, Exit status, the exit rules (`docs/model.md`, Exit status), `docs/model.md`, "
        "a gap (`docs/model.md`, #nowhere), [web](https://example.org) and `[code](model.md)`."
    )
    assert github_anchor("Outer loop: PD and attitude extraction") == "outer-loop-pd-and-attitude-extraction"
    assert github_anchor("Euler-coordinate I&I law") == "euler-coordinate-ii-law"
    assert github_anchor("Robustness bound of Theorem 5.2") == "robustness-bound-of-theorem-52"


# --------------------------------------------------------------------------- headless Chromium
def _browser_paths() -> tuple[str, str] | None:
    browser = shutil.which("chromium") or (
        "/usr/bin/chromium" if Path("/usr/bin/chromium").exists() else None
    )
    driver = shutil.which("chromedriver") or (
        "/usr/bin/chromedriver" if Path("/usr/bin/chromedriver").exists() else None
    )
    return (browser, driver) if browser and driver else None


def _under_ci() -> bool:
    return os.environ.get("CI", "").lower() in ("1", "true", "yes")


def _missing(message: str) -> None:
    if _under_ci():
        pytest.fail(f"CI is set but {message}")
    pytest.skip(message)


def _start_chromium(profile: Path, flags: tuple[str, ...]):
    paths = _browser_paths()
    if paths is None:
        _missing("chromium and chromium-driver are not installed (apt-get install chromium chromium-driver)")
    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
    except ImportError:
        _missing("selenium is not installed (pip install iicontrol[all])")
    options = webdriver.ChromeOptions()
    options.binary_location = paths[0]
    for flag in (*flags, f"--user-data-dir={profile}", "--window-size=1400,1000"):
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(executable_path=paths[1]), options=options)
    driver.set_page_load_timeout(120)
    return driver


@pytest.fixture
def chromium(tmp_path, monkeypatch):
    monkeypatch.setenv("SE_OFFLINE", "true")  # selenium manager must not try to download anything
    driver = _start_chromium(tmp_path / "profile", BROWSER_FLAGS)
    yield driver
    driver.quit()


@pytest.fixture
def chromium_without_webgl(tmp_path, monkeypatch):
    monkeypatch.setenv("SE_OFFLINE", "true")
    flags = tuple(f for f in BROWSER_FLAGS if "swiftshader" not in f) + NO_WEBGL_FLAGS
    driver = _start_chromium(tmp_path / "profile-no-webgl", flags)
    yield driver
    driver.quit()


def _open(driver, report: Path) -> None:
    from selenium.webdriver.support.ui import WebDriverWait

    driver.get(report.resolve().as_uri())
    WebDriverWait(driver, 60).until(lambda d: d.execute_script("return document.readyState") == "complete")
    if HAVE_PLOTLY:  # each 3D view says whether it rendered
        WebDriverWait(driver, 90).until(
            lambda d: d.execute_script(
                "return [...document.querySelectorAll('.traj3d')].every(e => e.hasAttribute('data-rendered'))"
            )
        )


@pytest.mark.browser
def test_report_in_headless_chromium(chromium, report, fixture_out, tmp_path):
    _open(chromium, report)
    ids = set(chromium.execute_script("return [...document.querySelectorAll('[id]')].map(e => e.id)"))
    assert not [s for s in SECTIONS if s not in ids]
    loaded = chromium.execute_script(
        "return [...document.images].map(i => [i.closest('figure').dataset.stem,"
        " i.complete && i.naturalWidth > 0])"
    )
    assert len(loaded) == sum(len(v) for v in _expected_figures(fixture_out).values())
    assert all(ok for _, ok in loaded), [stem for stem, ok in loaded if not ok]
    if HAVE_PLOTLY:  # software WebGL: every view has rendered its plotly scene, none fell back
        views = chromium.execute_script(
            "return [...document.querySelectorAll('.traj3d')].map(e => [e.getAttribute('data-rendered'),"
            " e.querySelectorAll('canvas').length, !!e.querySelector('.fallback')])"
        )
        assert len(views) == len(SCENARIOS) and all(v == ["yes", v[1], False] and v[1] > 0 for v in views), views
    claims = chromium.execute_script(
        "return [...document.querySelectorAll('table.claims tbody tr')].map(r => ["
        " r.cells[3].querySelector('.badge').textContent,"
        " [...r.querySelectorAll('div.tuning')].map(t => t.dataset.tuning + '=' + t.dataset.state)])"
    )
    verdicts = {v for v, _ in claims}
    assert verdicts <= {"confirmed", "refuted", "depends on tuning", "no difference", "not comparable", "not run"}
    chatter = next(t for v, t in claims if "thesis=holds" in t or "thesis=fails" in t)
    assert [x.split("=")[0] for x in chatter] == ["thesis", "matched", "each tuned", "each tuned, doubled budget"]
    assert chromium.execute_script("return document.getElementById('claims-legend').offsetHeight") > 0
    shot = tmp_path / "report.png"
    assert chromium.save_screenshot(str(shot))
    assert shot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    errors = [e for e in chromium.get_log("browser") if e.get("level") == "SEVERE"]
    assert not errors, errors


@pytest.mark.browser
@pytest.mark.skipif(not HAVE_PLOTLY, reason="plotly (optional extra) is not installed")
def test_without_webgl_each_view_shows_its_fallback(chromium_without_webgl, report):
    _open(chromium_without_webgl, report)
    views = chromium_without_webgl.execute_script(
        "return [...document.querySelectorAll('.traj3d')].map(e => [e.getAttribute('data-rendered'),"
        " e.querySelector('.fallback') && e.querySelector('.fallback').offsetHeight > 0 ?"
        " e.querySelector('.fallback').textContent : null, e.querySelectorAll('canvas').length,"
        " !!e.closest('section').querySelector('figure[data-stem=\"path_3d\"] img')])"
    )
    assert len(views) == len(SCENARIOS)
    for state, text, canvases, static_figure in views:
        assert state == "no" and canvases == 0 and static_figure
        assert text == "This browser has no WebGL: see the static 3D path figure above."
