"""The committed figures are what their committed datasets draw, byte for byte: every figure
of the quick study (results/quick/<grid>/figures/) is drawn again from the dataset it reads
(workflow/scripts/studies/figures.py) and compared with the file in git. A figure file holds no
date (plotkit.FIXED_METADATA), so a redraw of unchanged data changes no byte."""

import logging
from pathlib import Path

import pytest

from studies.figures import dataset_of, figure

QUICK = Path(__file__).resolve().parents[2] / "results" / "quick"
FIGURES = sorted((png.parent.parent, png.stem) for png in QUICK.glob("*/figures/*.png"))


def test_the_quick_study_has_figures():
    grids = {folder.name for folder, _ in FIGURES}
    assert grids == {"n1380", "n10480"}
    for grid in grids:
        assert {"fig4", "fig6", "fig7", "fig8", "fig9"} <= {name for folder, name in FIGURES if folder.name == grid}


@pytest.mark.parametrize("folder, name", FIGURES, ids=[f"{f.name}-{n}" for f, n in FIGURES])
def test_a_quick_figure_redrawn_from_its_committed_dataset_is_the_committed_file(folder, name, tmp_path):
    out = {"png": tmp_path / f"{name}.png", "pdf": tmp_path / f"{name}.pdf", "caption": tmp_path / f"{name}.txt"}
    figure(name, str(folder / f"{dataset_of(name)}.nc"), {k: str(v) for k, v in out.items()},
           logging.getLogger(__name__))
    for key, ext in (("png", "png"), ("pdf", "pdf"), ("caption", "txt")):
        assert out[key].read_bytes() == (folder / "figures" / f"{name}.{ext}").read_bytes(), f"{name}.{ext}"
