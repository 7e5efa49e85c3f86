"""The Snakemake report: from the committed datasets only (as in a fresh
clone), `snakemake figures ... --forceall` then `snakemake --report` build one
self-contained HTML file with every figure, Table 1 and the study's config."""

import base64
import csv
import re
import shutil
from pathlib import Path

import pytest

from conftest import snakemake as run_snakemake

REPO = Path(__file__).resolve().parents[2]
FIGURES = ("fig3", "fig4", "fig5", "fig6", "fig7", "fig8", "fig9")
GRIDS = ("n1380", "n10480")  # the quick study's grids (config/config.yaml)
DATASETS = ("timeseries.nc", "summary.nc", "final_state.nc")
PNG = b"\x89PNG\r\n\x1a\n"


def snakemake(cwd, *args):
    return run_snakemake(cwd, *args, check=True)


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    wd = tmp_path_factory.mktemp("report")
    shutil.copy(REPO / "Snakefile", wd / "Snakefile")
    for name in ("workflow", "config"):
        shutil.copytree(REPO / name, wd / name, ignore=shutil.ignore_patterns("__pycache__", "site"))
    for grid in GRIDS:  # what a fresh clone has: the committed datasets, no runs
        (wd / "results" / "quick" / grid).mkdir(parents=True)
        for name in DATASETS:
            shutil.copy(REPO / "results" / "quick" / grid / name, wd / "results" / "quick" / grid / name)
    shutil.copy(REPO / "results" / "quick" / "table1.csv", wd / "results" / "quick" / "table1.csv")
    snakemake(wd, "figures", "--cores", "2", "--config", "from_datasets=True", "--forceall")  # independent figure jobs
    out = snakemake(wd, "--report", "report.html", "--config", "from_datasets=True")
    assert "Report created" in out.stdout + out.stderr
    return wd, (wd / "report.html").read_text()


def embedded_pngs(html: str) -> list[bytes]:
    """Every base64 PNG in the page, decoded."""
    blobs = re.findall(r"iVBORw0KGgo[A-Za-z0-9+/=]+", html)
    return [base64.b64decode(b + "=" * (-len(b) % 4)) for b in blobs]


def test_report_embeds_every_figure(report):
    wd, html = report
    pngs = embedded_pngs(html)
    figures = {(grid, fig): (wd / "results" / "quick" / grid / "figures" / f"{fig}.png").read_bytes()
               for grid in GRIDS for fig in FIGURES}
    assert all(p.startswith(PNG) for p in pngs)
    for (grid, fig), data in figures.items():
        assert data in pngs, f"{grid}/{fig}.png is not embedded"
        assert f"results/quick/{grid}/figures/{fig}.png" in html
        text = (wd / "results" / "quick" / grid / "figures" / f"{fig}.txt").read_text()
        plain = re.match(r"[ -~]*", text).group(0)  # up to the first character HTML or JSON would escape
        plain = re.split(r"[<>&\"\\]", plain)[0]
        assert len(plain) > 20 and plain in html, fig  # the script's own caption


def test_report_holds_table1_and_the_config(report):
    wd, html = report
    with open(wd / "results" / "quick" / "table1.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert html.count("<table") >= 1 and "ratio_to_gtx480" in html
    for row in rows:
        assert row["seconds_per_step"] in html, row["N"]
    config = (wd / "results" / "quick" / "config.yaml").read_text()
    assert "study: quick" in config and "from_datasets" not in config
    assert "steady_fraction" in html and "results/quick/config.yaml" in html
    for category in ("Figures", "Table 1", "Study"):
        assert category in html


def test_report_is_self_contained(report):
    _, html = report
    assert not re.findall(r"""(?:src|href)\s*=\s*["']?(?:https?:)?//""", html)
    assert "system-message" not in html  # every caption rendered without a docutils error
