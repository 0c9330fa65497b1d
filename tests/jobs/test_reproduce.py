"""The main job on short trials (SMALL settings; QUICK as well in ``make test-all``): every
output, the tables, and the verdict."""

import json
import math
import re
import shutil
import subprocess
import urllib.parse
from dataclasses import replace
from pathlib import Path

import pandas as pd
import pytest
from typer.testing import CliRunner

import shipid.jobs.reproduce as reproduce_job
from shipid import InputError, Trial
from shipid.cli import app
from shipid.jobs.reproduce import PAPER, QUICK, Settings, reproduce
from shipid.jobs.reproduce import run as reproduce_run
from shipid.manoeuvres import Turning, ZigZag
from shipid.terms import COEFFICIENT_NAMES

pytestmark = pytest.mark.slow  # end to end: a short reproduction

TRAINING = [
    "turning_35_starboard",
    "zigzag_10_10_starboard",
    "zigzag_15_15_starboard",
    "zigzag_20_20_starboard",
]


SMALL = replace(
    QUICK,
    training_duration=60.0,
    grid_C=(1e4, 1e8),
    grid_epsilon=(0.0,),
    unseen=(Turning(math.radians(35), side="port"), ZigZag(math.radians(20), math.radians(10))),
)
"""QUICK on 60 s training trials, a 2 x 1 grid and two unseen manoeuvres (a turn, a zig-zag):
every stage, table and figure kind of the job at about a third of QUICK's cost."""
NO_STUDY = replace(SMALL, study_seeds=0)


@pytest.fixture(
    scope="module",
    params=[SMALL, pytest.param(QUICK, marks=pytest.mark.long)],
    ids=["small", "quick"],
)
def settings(request) -> Settings:
    """SMALL in ``make test``; QUICK (four unseen manoeuvres, the full 2 x 2 grid, 120 s
    training trials) as well in ``make test-all``."""
    return request.param


@pytest.fixture(scope="module")
def results(tmp_path_factory, settings):
    return reproduce(tmp_path_factory.mktemp("job") / "results", settings=settings)


def figures(settings: Settings) -> int:
    """Figures of the report: each training manoeuvre, each unseen one, the noise study."""
    return len(settings.training) + len(settings.unseen) + 1


def test_every_output_is_written(results, settings):
    assert results.stat().st_mode & 0o055 == 0o055  # readable by others, not a private temp dir
    for name in ("report.md", "report.html"):
        assert (results / name).stat().st_size > 1000
    for stem in ("table3", "table4", "table5"):
        assert (results / "tables" / f"{stem}.md").exists() and (
            results / "tables" / f"{stem}.csv"
        ).exists()
    for stem in ("fig1", "fig2", "fig3", "fig4"):
        assert (results / "figures" / f"{stem}.png").stat().st_size > 10_000
        assert not (results / "figures" / f"{stem}.svg").exists()  # PNG unless asked
    assert len(list((results / "figures").glob("generalisation_*.png"))) == len(settings.unseen)
    for name in ("faithful", "grid", "improved"):
        document = json.loads((results / "coefficients" / f"{name}.json").read_text())
        assert set(document["coefficients"]) == set(COEFFICIENT_NAMES)
    assert [Trial.read(results / "trials" / f"{n}.csv").name for n in TRAINING] == TRAINING
    assert (results / "figures" / "noise_study.png").stat().st_size > 10_000
    summary = pd.read_csv(results / "noise_study" / "summary.csv")
    assert list(summary["method"]) == list(settings.study_methods)
    assert (results / "noise_study" / "runs.csv").exists()


def test_improved_is_the_refined_best_method_and_the_noisy_example_says_how_far_to_trust_it(
    results,
):
    improved = json.loads((results / "coefficients" / "improved.json").read_text())
    assert improved["method"].endswith("+output-error")  # clean data: the refinement is kept
    start = improved["diagnostics"]["refinement"]["start_summary"]
    assert improved["summary"]["median_error_pct"] < start["median_error_pct"]
    noisy = json.loads((results / "coefficients" / "noisy_improved.json").read_text())
    report = (results / "report.md").read_text()
    assert "## Noisy trials: a small noise study" in report
    uncertainty = noisy["diagnostics"]["uncertainty"]  # this seed's refinement is kept
    assert uncertainty["undetermined"]  # short trials leave some coefficients undetermined
    rows = [line.split("|") for line in report.splitlines() if line.startswith("| ")]
    flags = {
        grade: {row[1].strip() for row in rows if row[-2].strip() == grade}  # the flag column
        for grade in ("**undetermined**", "*uncertain*")
    }
    assert flags["**undetermined**"] == set(uncertainty["undetermined"])
    relative = uncertainty["relative_error_pct"]
    assert flags["*uncertain*"] == {n for n, v in relative.items() if 50 < v <= 100}
    assert "error in std. errors" in report and "within two standard errors for" in report


def test_tables_hold_all_coefficients_paper_values_and_improvement(results):
    tables = pd.concat(pd.read_csv(results / "tables" / f"table{k}.csv") for k in (3, 4, 5))
    assert sorted(tables["coefficient"]) == sorted(COEFFICIENT_NAMES)
    assert tables["paper_svr"].notna().all() and tables["paper_error_pct"].notna().all()
    assert set(tables.loc[tables["misprint"], "coefficient"]) == {"Yvvv", "Yvvr", "Nvvv", "Nvdd"}
    faithful, improved = tables["faithful_error_pct"].abs(), tables["improved_error_pct"].abs()
    assert improved.median() < faithful.median() and improved.max() < faithful.max()


def test_report_embeds_its_figures(results, settings):
    page = (results / "report.html").read_text()
    assert page.count("data:image/png;base64,") == figures(settings) and "figures/" not in page
    assert "FAIL" in (results / "report.md").read_text()  # the tactical diameter criterion


def test_existing_folder_needs_force_and_failures_keep_it(tmp_path, monkeypatch):
    out = tmp_path / "results"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    with pytest.raises(InputError, match="use --force"):
        reproduce(out, settings=QUICK)

    def broken(*args, **kwargs):
        raise RuntimeError("boom")

    monkeypatch.setattr(reproduce_run, "identify_all", broken)  # after the trials are staged
    with pytest.raises(RuntimeError):
        reproduce(out, force=True, settings=NO_STUDY)
    assert [p.name for p in tmp_path.iterdir()] == ["results"]
    assert (out / "keep.txt").read_text() == "mine"


def test_output_path_that_is_a_file_is_refused(tmp_path):
    target = tmp_path / "results"
    target.write_text("mine")
    with pytest.raises(InputError, match="is a file"):
        reproduce(target, force=True, settings=NO_STUDY)
    assert target.read_text() == "mine"


def test_an_unknown_figure_format_is_refused():
    with pytest.raises(InputError, match="figure formats"):
        Settings(figure_formats=("png", "gif"))


@pytest.mark.parametrize(
    ("flag", "seeds", "formats"),
    [
        ((), PAPER.study_seeds, ("png",)),
        (("--no-study",), 0, ("png",)),
        (("--svg",), PAPER.study_seeds, ("png", "svg")),
    ],
)
def test_cli_runs_the_paper_settings_with_or_without_the_study(
    monkeypatch, tmp_path, flag, seeds, formats
):
    seen = {}

    def fake(out, force, progress, settings):
        seen.update(out=out, settings=settings)
        return out

    monkeypatch.setattr(reproduce_job, "reproduce", fake)
    result = CliRunner().invoke(app, ["reproduce", "--out", str(tmp_path / "r"), *flag])
    assert result.exit_code == 0, result.output
    assert seen["settings"].study_seeds == seeds
    assert seen["settings"].figure_formats == formats
    assert seen["settings"].training_duration == reproduce_job.PAPER.training_duration


def test_cli_refuses_a_file_as_output_with_exit_2(tmp_path):
    target = tmp_path / "results"
    target.write_text("mine")
    result = CliRunner().invoke(app, ["reproduce", "--out", str(target), "--force"])
    assert result.exit_code == 2 and "is a file" in " ".join(result.output.split())
    assert target.read_text() == "mine"


_PROBE = """<script>
window.addEventListener("load", () => {
  const width = document.documentElement.clientWidth;
  const overflowing = [...document.body.querySelectorAll("*")]
    .filter((e) => !e.parentElement.closest(".scroll"))
    .filter((e) => e.getBoundingClientRect().right > width + 0.5)
    .map((e) => e.tagName + ": " + e.textContent.slice(0, 60));
  const probe = document.createElement("pre");
  probe.id = "probe";
  probe.textContent = encodeURIComponent(JSON.stringify({
    width, page: document.documentElement.scrollWidth, overflowing,
    images: [...document.images].map((i) => i.complete ? i.naturalWidth : 0),
  }));
  document.body.appendChild(probe);
});
</script>"""


def _render(chromium: str, page: Path, width: int) -> dict:
    """Load ``page`` in headless Chromium ``width`` px wide; the probe's findings."""
    probed = page.with_name(f"probe_{width}.html")
    probed.write_text(page.read_text().replace("</body>", _PROBE + "</body>"))
    done = subprocess.run(
        [chromium, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
         "--no-first-run", "--disable-background-networking", "--disable-component-update",
         "--disable-sync", f"--user-data-dir={page.parent / f'chromium_{width}'}",
         f"--window-size={width},900", "--virtual-time-budget=10000", "--dump-dom",
         probed.as_uri()],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    found = re.search(r'<pre id="probe">([^<]*)</pre>', done.stdout)
    assert found, f"chromium rendered no probe: {done.stderr[-2000:]}"
    return json.loads(urllib.parse.unquote(found.group(1)))


@pytest.mark.parametrize("width", [1280, 500])  # 500: the narrowest headless window
def test_report_renders_in_chromium_every_figure_loaded_nothing_wider_than_the_page(
    results, settings, chromium, tmp_path, width
):
    page = tmp_path / "report.html"
    shutil.copy(results / "report.html", page)
    seen = _render(chromium, page, width)
    images = seen["images"]
    assert len(images) == figures(settings) and all(w > 0 for w in images), images
    assert seen["overflowing"] == [] and seen["page"] <= seen["width"], seen["overflowing"][:5]
