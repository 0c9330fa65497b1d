"""The main job on short trials (QUICK settings): every output, the tables, and the verdict."""

import json

import pandas as pd
import pytest

from shipid import InputError, Trial
from shipid import reproduce as reproduce_module
from shipid.reproduce import QUICK, reproduce
from shipid.terms import COEFFICIENT_NAMES

TRAINING = [
    "turning_35_starboard",
    "zigzag_10_10_starboard",
    "zigzag_15_15_starboard",
    "zigzag_20_20_starboard",
]


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    return reproduce(tmp_path_factory.mktemp("job") / "results", settings=QUICK)


def test_every_output_is_written(results):
    assert results.stat().st_mode & 0o055 == 0o055  # readable by others, not a private temp dir
    for name in ("report.md", "report.html"):
        assert (results / name).stat().st_size > 1000
    for stem in ("table3", "table4", "table5"):
        assert (results / "tables" / f"{stem}.md").exists() and (
            results / "tables" / f"{stem}.csv"
        ).exists()
    for stem in ("fig1", "fig2", "fig3", "fig4"):
        assert (results / "figures" / f"{stem}.png").stat().st_size > 10_000
        assert (results / "figures" / f"{stem}.svg").exists()
    assert len(list((results / "figures").glob("generalisation_*.png"))) == 4
    for name in ("faithful", "grid", "improved"):
        document = json.loads((results / "coefficients" / f"{name}.json").read_text())
        assert set(document["coefficients"]) == set(COEFFICIENT_NAMES)
    assert [Trial.read_csv(results / "trials" / f"{n}.csv").name for n in TRAINING] == TRAINING


def test_tables_hold_all_coefficients_paper_values_and_improvement(results):
    tables = pd.concat(pd.read_csv(results / "tables" / f"table{k}.csv") for k in (3, 4, 5))
    assert sorted(tables["coefficient"]) == sorted(COEFFICIENT_NAMES)
    assert tables["paper_svr"].notna().all() and tables["paper_error_pct"].notna().all()
    assert set(tables.loc[tables["misprint"], "coefficient"]) == {"Yvvv", "Yvvr", "Nvvv", "Nvdd"}
    faithful, improved = tables["faithful_error_pct"].abs(), tables["improved_error_pct"].abs()
    assert improved.median() < faithful.median() and improved.max() < faithful.max()


def test_report_embeds_its_figures(results):
    page = (results / "report.html").read_text()
    assert page.count("data:image/png;base64,") == 8 and "figures/" not in page
    assert "FAIL" in (results / "report.md").read_text()  # the tactical diameter criterion


def test_existing_folder_needs_force_and_failures_keep_it(tmp_path, monkeypatch):
    out = tmp_path / "results"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    with pytest.raises(InputError, match="use --force"):
        reproduce(out, settings=QUICK)

    def broken(*args, **kwargs):
        raise RuntimeError("boom")

    monkeypatch.setattr(reproduce_module, "assess", broken)
    with pytest.raises(RuntimeError):
        reproduce(out, force=True, settings=QUICK)
    assert [p.name for p in tmp_path.iterdir()] == ["results"]
    assert (out / "keep.txt").read_text() == "mine"


def test_output_path_that_is_a_file_is_refused(tmp_path):
    target = tmp_path / "results"
    target.write_text("mine")
    with pytest.raises(InputError, match="is a file"):
        reproduce(target, force=True, settings=QUICK)
    assert target.read_text() == "mine"
