"""The reproduction study (config/reproduction.yaml) on a tiny config, end to end:
N = 300 at two shear rates under both force conventions, a few dozen steps, and a
strain grid whose runs continue those (slow).

The full study runs for hours; its dry run is in test_workflow.py, its specs in
test_specs.py.
"""

import numpy as np
import pytest
import xarray as xr
import yaml

import simcore
from test_workflow import REPO, snakemake, workdir

STEPS = 20  # of the base's dt (the shipped config's, 1.6e-6 s: 32 us)
CONFIG = yaml.safe_load((REPO / "config" / "reproduction.yaml").read_text())
BASE = CONFIG["reproduction"]["base"]
DT = BASE["dt"]


def tiny(cfg):
    r = cfg["reproduction"]
    r["base"].update(N=300, t_end=STEPS * DT, checkpoint_every=10)
    sweep = {"N": [300], "shear_rate": [500, 1000], "force_convention": ["si", "paper"], "seed": [0]}
    r["grids"] = {"n300": {"sweep": sweep},
                  # twice as long at 500 1/s; 1000 1/s reaches that strain in the base's span
                  "strain": {"sweep": sweep, "min_strain": 500 * 2 * STEPS * DT, "continues": "n300"}}
    return cfg


@pytest.mark.slow
def test_tiny_reproduction_end_to_end(tmp_path):
    wd = workdir(tmp_path)
    path = wd / "config" / "reproduction.yaml"
    path.write_text(yaml.safe_dump(tiny(yaml.safe_load(path.read_text())), sort_keys=False))
    out = snakemake(wd, "reproduction", "--cores", "2")
    res = wd / "results" / "reproduction"
    assert "rule simulate" in out.stdout + out.stderr
    verdict = simcore.read_csv(str(res / "verdict.csv"))
    assert {r["force_convention"] for r in verdict} == {"si", "paper"}
    assert {r["verdict"] for r in verdict} <= {"pass", "fail"} and {r["figure"] for r in verdict} >= {"4", "5", "6", "7", "8"}
    assert all(r["N"] in ("300", "all") for r in verdict)  # the strain grid is reported apart, not judged
    md = (res / "REPRODUCTION.md").read_text()
    assert "Passed: **si**" in md and "every rate to a strain" in md
    for grid in ("n300", "strain"):
        for fig in ("fig4", "fig5", "fig6", "fig7", "fig8", "fig9"):
            assert (res / grid / "figures" / f"{fig}.png").read_bytes()[:4] == b"\x89PNG", (grid, fig)
        assert "Line style: force_convention" in (res / grid / "figures" / "fig4.txt").read_text()
        summary = xr.open_dataset(res / grid / "summary.nc")
        assert summary["stress_steady"].dims == ("N", "shear_rate", "force_convention", "seed")
        assert "L_all_over_L0_steady" in summary and summary.attrs["study"] == f"reproduction/{grid}"
    # the paper convention's forces are 4 pi larger: dt / 13, samples at the same times (13x the steps)
    runs = res / "n300" / "runs" / "N~300"
    paper = yaml.safe_load((runs / "shear_rate~500" / "force_convention~paper" / "seed~0" / "params.yaml").read_text())
    assert paper["dt"] == pytest.approx(DT / 13) and paper["metrics_every"] == 13 * BASE["metrics_every"] and paper["topology"] == "on"
    ts = xr.open_dataset(res / "n300" / "timeseries.nc")
    assert np.isfinite(ts["stress"].sel(shear_rate=500, force_convention="paper")).all()
    # the strain grid continues the 500 1/s runs; at 1000 1/s it is the n300 run itself
    assert not (res / "strain" / "runs" / "N~300" / "shear_rate~1000").exists()
    continued = {}
    for conv in ("si", "paper"):
        point = f"N~300/shear_rate~500/force_convention~{conv}/seed~0"
        log = (res / "strain" / "logs" / "simulate" / f"{point}.log").read_text()
        assert f"continued results/reproduction/n300/runs/{point}/run.nc from step" in log
        with xr.open_dataset(res / "strain" / "runs" / point / "run.nc") as run:
            assert run.attrs["continued_from"] == f"results/reproduction/n300/runs/{point}/run.nc"
            assert float(run["time"][-1]) == pytest.approx(2 * STEPS * DT)
            continued[conv] = run.load()
    # bit-identical to the run made that long from the start (si: 2 x STEPS steps)
    prm = yaml.safe_load((res / "strain" / "runs" / "N~300/shear_rate~500/force_convention~si/seed~0"
                          / "params.yaml").read_text())
    direct = simcore.run(prm)
    for name in ("stress", "c_over_c0", "L_over_L0", "position"):
        np.testing.assert_array_equal(continued["si"][name].values, direct[name].values, err_msg=name)
    assert continued["si"]["frame_time"].values.tolist() == pytest.approx([0.0, STEPS * DT, 2 * STEPS * DT])
