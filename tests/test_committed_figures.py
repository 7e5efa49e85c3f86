"""The committed figures are what their committed datasets draw, byte for byte: every figure
of results/quick/ is drawn again from the dataset it reads (workflow/scripts/studies/figures.py)
and compared with the file in git. A figure file holds no date (plotkit.FIXED_METADATA), so a
redraw of unchanged data changes no byte."""

import logging
from pathlib import Path

import pytest

from studies.figures import dataset_of, figure

RESULTS = Path(__file__).resolve().parents[1] / "results"
QUICK = sorted(p.stem for p in (RESULTS / "quick" / "figures").glob("*.png"))


def test_the_quick_study_has_figures():
    assert {"fig3", "fig4", "fig5", "fig6", "fig7", "fig8", "fig9"} <= set(QUICK)


@pytest.mark.parametrize("name", QUICK)
def test_a_quick_figure_redrawn_from_its_committed_dataset_is_the_committed_file(name, tmp_path):
    out = {"png": tmp_path / f"{name}.png", "pdf": tmp_path / f"{name}.pdf", "caption": tmp_path / f"{name}.txt"}
    figure(name, str(RESULTS / "quick" / f"{dataset_of(name)}.nc"), {k: str(v) for k, v in out.items()},
           logging.getLogger(__name__))
    committed = RESULTS / "quick" / "figures"
    for key, ext in (("png", "png"), ("pdf", "pdf"), ("caption", "txt")):
        assert out[key].read_bytes() == (committed / f"{name}.{ext}").read_bytes(), f"{name}.{ext}"
