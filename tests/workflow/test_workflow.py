"""The Snakemake workflow: a tiny study end to end, sweep dimensions, numbers
as users write them in YAML, the figures-only target, lint, the paper grid's
dry run and bad configs.

Each pipeline test copies Snakefile, workflow/ and config/ into a temporary
directory and runs Snakemake there (a few dozen steps of N = 300).
"""

import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
import yaml

from conftest import snakemake as run_snakemake
from conftest import workdir
from reference import contact_pairs_brute
from reference import label_chains as label_chains_networkx
import simcore
from simcore import contact_pairs, label_chains, min_gap

REPO = Path(__file__).resolve().parents[2]

FIGURES = ("fig3", "fig4", "fig5", "fig6", "fig7", "fig8", "fig9", "profile", "topology", "chain_sizes")
TINY = {
    "study": "tiny",
    "sweep": {"N": [300], "shear_rate": [200, 500]},
    "fixed": {"t_end": 2.0e-6, "metrics_every": 10, "backend": "cpu"},
    "bench": {"N": [300], "steps": 3, "repeats": 2},
}


def snakemake(cwd: Path, *args, check=True) -> subprocess.CompletedProcess:
    return run_snakemake(cwd, *args, check=check)


def job_counts(output: str) -> dict:
    """{rule: count} from the 'Job stats' table of a dry run."""
    table = output[output.index("Job stats:"):]
    return {m.group(1): int(m.group(2)) for m in re.finditer(r"^(\w+)\s+(\d+)$", table, re.M)}


@pytest.fixture(scope="module")
def tiny_study(tmp_path_factory):
    wd = workdir(tmp_path_factory.mktemp("tiny"), TINY)
    snakemake(wd, "all", "trajectories", "--cores", "2", "--configfile", "study.yaml")
    return wd / "results" / "tiny"


@pytest.mark.slow
def test_tiny_study_end_to_end(tiny_study):
    ts = xr.open_dataset(tiny_study / "timeseries.nc")
    summary = xr.open_dataset(tiny_study / "summary.nc")
    for name in ("stress", "c_over_c0", "L_over_L0", "n_spanning"):
        assert ts[name].dims == ("N", "shear_rate", "time")
    assert ts.sizes["time"] == 5  # samples at steps 0, 10, 20, 30, 40
    assert ts["shear_rate"].values.tolist() == [200.0, 500.0]
    assert ts["shear_rate"].attrs["units"] == "1/s"
    assert ts["time"].attrs["units"] == "s"
    for name in ("L_over_L0_steady", "c_over_c0_steady", "stress_steady", "stress_steady_std", "stress_peak"):
        assert summary[name].dims == ("N", "shear_rate")
    assert summary["stress_peak"].attrs["units"] == "Pa"
    for ds in (ts, summary):
        for name, var in ds.variables.items():
            if var.dtype.kind in "fiu":
                assert "units" in var.attrs, f"{name} has no units"
    # the peak is the largest sample; the steady mean lies inside the run's range
    peak = ts["stress"].max("time")
    np.testing.assert_allclose(summary["stress_peak"], peak)
    assert (summary["c_over_c0_steady"] <= ts["c_over_c0"].max("time") + 1e-12).all()

    final = xr.open_dataset(tiny_study / "final_state.nc")
    assert final.attrs["point"] == "N~300/shear_rate~500"
    assert final["chain_label"].dims == ("particle",)
    # networkx on the final frame agrees with the core's last sample
    for key in ("n_chains", "n_spanning", "L_over_L0", "c_over_c0"):
        assert np.isclose(final.attrs[key], final.attrs[f"core_{key}"]), key

    for fig in FIGURES:
        for ext in ("png", "pdf", "txt"):
            path = tiny_study / "figures" / f"{fig}.{ext}"
            assert path.stat().st_size > 0, path
        assert (tiny_study / "figures" / f"{fig}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert (tiny_study / "figures" / f"{fig}.pdf").read_bytes()[:5] == b"%PDF-"
    assert "τ_y =" in (tiny_study / "figures" / "fig8.txt").read_text()
    assert "paper's shear rate of 200" in (tiny_study / "figures" / "fig5.txt").read_text()
    table = (tiny_study / "table1.csv").read_text().splitlines()
    assert table[0].startswith("N,h_mm,seconds_per_step")
    assert table[1].startswith("300,")
    assert "| N | h [mm] |" in (tiny_study / "table1.md").read_text()
    assert not list(tiny_study.rglob(".*.tmp*")), "temporary files left behind"


@pytest.mark.slow
def test_tiny_study_writes_a_trajectory_per_run(tiny_study):
    import netCDF4

    for shear_rate in (200, 500):
        run = xr.open_dataset(tiny_study / "runs" / "N~300" / f"shear_rate~{shear_rate}" / "run.nc")
        with netCDF4.Dataset(tiny_study / "runs" / "N~300" / f"shear_rate~{shear_rate}" / "trajectory.nc") as nc:
            assert nc.Conventions == "AMBER"
            coords = nc.variables["coordinates"][:]
        assert coords.shape == (2, 300, 3)  # snapshots: first_last
        np.testing.assert_allclose(coords, run.position.values * 1e10, rtol=0, atol=0.05)  # float32 angstrom


@pytest.mark.slow
def test_datasets_follow_cf(tiny_study):
    from helpers import check_cf_file

    for name in ("timeseries.nc", "summary.nc", "final_state.nc"):
        check_cf_file(tiny_study / name)
    import netCDF4

    with netCDF4.Dataset(tiny_study / "timeseries.nc") as nc:
        assert not [v for v in nc.variables.values() if "coordinates" in v.ncattrs()]


@pytest.mark.slow
def test_figures_from_datasets_without_simulating(tiny_study, tmp_path):
    wd = workdir(tmp_path / "copy", TINY)
    results = wd / "results" / "tiny"
    results.mkdir(parents=True)
    for name in ("timeseries.nc", "summary.nc", "final_state.nc", "table1.csv"):
        shutil.copy(tiny_study / name, results / name)
    out = snakemake(wd, "figures", "--cores", "1", "--configfile", "study.yaml",
                    "--config", "from_datasets=True")
    assert "rule simulate" not in out.stdout + out.stderr
    assert not (results / "runs").exists()
    for fig in FIGURES:  # the same datasets drawn again: the same bytes (no dates in a figure file)
        for ext in ("png", "pdf", "txt"):
            assert (results / "figures" / f"{fig}.{ext}").read_bytes() == \
                (tiny_study / "figures" / f"{fig}.{ext}").read_bytes(), f"{fig}.{ext}"
    assert (results / "table1.md").exists()
    before = {f.name: f.read_bytes() for f in (results / "figures").iterdir()}
    out = snakemake(wd, "figures", "--cores", "1", "--configfile", "study.yaml", "--config", "from_datasets=True",
                    "--forcerun", "figure")
    assert "rule figure:" in out.stdout + out.stderr  # the rule ran again
    assert {f.name: f.read_bytes() for f in (results / "figures").iterdir()} == before


@pytest.mark.slow
def test_extra_sweep_dimensions(tmp_path):
    """seed adds error bars; H0 a line style; dipole_model a facet: no code change."""
    config = {
        "study": "dims",
        "sweep": {"N": [300], "H0": ["5.0e4", 1.0e5], "dipole_model": ["mutual", "fixed"],
                  "shear_rate": [500], "seed": [0, 1]},
        "fixed": {"t_end": 1.0e-6, "metrics_every": 10, "backend": "cpu"},
    }
    wd = workdir(tmp_path, config)
    results = wd / "results" / "dims"
    targets = [f"results/dims/{n}" for n in ("timeseries.nc", "summary.nc")]
    targets += [f"results/dims/figures/{f}.png" for f in ("fig4", "fig5", "fig8")]
    snakemake(wd, *targets, "--cores", "2", "--configfile", "study.yaml")  # targets first: --configfile takes a list
    assert (results / "runs" / "N~300" / "H0~50000" / "dipole_model~fixed" / "shear_rate~500"
            / "seed~1" / "run.nc").exists()
    for name in ("timeseries.nc", "summary.nc"):
        ds = xr.open_dataset(results / name)
        assert list(ds.sizes)[:5] == ["N", "H0", "dipole_model", "shear_rate", "seed"]
        assert ds["seed"].values.tolist() == [0, 1]
        assert ds["H0"].values.tolist() == [5.0e4, 1.0e5]
        assert ds["H0"].attrs["units"] == "A/m"
    summary = xr.open_dataset(results / "summary.nc")
    assert summary["stress_steady"].dims == ("N", "H0", "dipole_model", "shear_rate", "seed")
    # different seeds are different runs
    assert not np.array_equal(summary["c_over_c0_steady"].sel(seed=0), summary["c_over_c0_steady"].sel(seed=1))
    caption = (results / "figures" / "fig4.txt").read_text()
    assert "mean over 2 seeds" in caption and "Line style: H0" in caption and "Panels: dipole_model" in caption
    fig5 = (results / "figures" / "fig5.txt").read_text()
    assert "no 200 1/s" in fig5 and "500 1/s" in fig5


# A study config as users write it: PyYAML (YAML 1.1) reads 5.0e4 and 1e5, with
# no sign in the exponent, as strings.
NEW_DIMENSION = """\
study: newdim
sweep:
  N: [300]
  shear_rate: [100.0, 500.0]
  H0: [5.0e4, 1.0e5]            # a new dimension [A/m]
fixed:
  dt: 5.0e-8
  t_end: 2.0e-6                 # 40 steps
  metrics_every: 1e1
  backend: cpu
bench: {N: [300], steps: 3, repeats: 2}
"""


@pytest.mark.slow
def test_new_dimension_written_as_users_write_yaml(tmp_path):
    """H0 given as 5.0e4 and 1.0e5: the whole study runs, and the datasets have an
    H0 dimension of floats (issue 19: the strings came back at each configfile
    line, and Fig. 3's choice of run stopped with "50000.0 is not in list")."""
    assert yaml.safe_load(NEW_DIMENSION)["sweep"]["H0"] == ["5.0e4", "1.0e5"]
    wd = workdir(tmp_path)
    (wd / "study.yaml").write_text(NEW_DIMENSION)
    targets = [f"results/newdim/{name}" for name in ("timeseries.nc", "summary.nc", "final_state.nc",
                                                      "figures/fig4.txt", "config.yaml")]
    snakemake(wd, *targets, "--cores", "2", "--configfile", "study.yaml")
    results = wd / "results" / "newdim"
    for shear_rate in (100, 500):
        for h0 in (50000, 100000):
            assert (results / "runs" / "N~300" / f"shear_rate~{shear_rate}" / f"H0~{h0}" / "run.nc").exists()
    for name in ("timeseries.nc", "summary.nc"):
        ds = xr.open_dataset(results / name)
        assert list(ds.sizes)[:3] == ["N", "shear_rate", "H0"]
        assert ds["H0"].dtype == np.float64
        assert ds["H0"].values.tolist() == [50000.0, 100000.0]
        assert ds["H0"].attrs["units"] == "A/m"
    assert xr.open_dataset(results / "timeseries.nc").sizes["time"] == 5  # steps 0, 10, ..., 40
    summary = xr.open_dataset(results / "summary.nc")
    assert summary["stress_peak"].dims == ("N", "shear_rate", "H0")
    assert xr.open_dataset(results / "final_state.nc").attrs["point"] == "N~300/shear_rate~500/H0~50000"
    assert "Line style: H0" in (results / "figures" / "fig4.txt").read_text()
    written = yaml.safe_load((results / "config.yaml").read_text())  # the normalised config
    assert written["sweep"]["H0"] == [50000.0, 100000.0] and written["fixed"]["metrics_every"] == 10


SPELLINGS = """\
study: spellings
sweep:
  N: [3e2]
  shear_rate: [1e2, 5.0e+2]
  H0: [5.0e4, 1e5, 1.5e+5, 200000, 2.5E5, "3.0e5"]
fixed:
  dt: 5e-8
  t_end: 2.0E-6
  dipole_tolerance: 1.5E-3
  metrics_every: 1.0e1
  seed: +1
snapshots: 2e1
steady_fraction: 5e-1
bench: {N: [3e2], steps: 2e0}
"""


def test_number_spellings_dry_run(tmp_path):
    """Every spelling of a number is that number: one run directory per H0, and
    Fig. 3's run found among them."""
    wd = workdir(tmp_path)
    (wd / "study.yaml").write_text(SPELLINGS)
    out = snakemake(wd, "-n", "--configfile", "study.yaml")
    assert job_counts(out.stdout)["simulate"] == 12
    for h0 in (50000, 100000, 150000, 200000, 250000, 300000):
        assert f"results/spellings/runs/N~300/shear_rate~500/H0~{h0}/run.nc" in out.stdout, h0
    assert "rule final_state:" in out.stdout


@pytest.mark.slow
def test_number_spellings_are_typed(tmp_path):
    """... an int where simcore wants one (N, metrics_every, seed; a whole float
    too), as the config written beside the results shows."""
    wd = workdir(tmp_path)
    (wd / "study.yaml").write_text(SPELLINGS)
    snakemake(wd, "results/spellings/config.yaml", "--cores", "1", "--configfile", "study.yaml")
    written = yaml.safe_load((wd / "results" / "spellings" / "config.yaml").read_text())
    assert written["sweep"] == {"N": [300], "shear_rate": [100.0, 500.0],
                                "H0": [50000.0, 100000.0, 150000.0, 200000.0, 250000.0, 300000.0]}
    assert type(written["sweep"]["N"][0]) is int
    assert written["fixed"] == {"dt": 5e-8, "t_end": 2e-6, "dipole_tolerance": 1.5e-3, "metrics_every": 10, "seed": 1}
    for key, value in written["fixed"].items():
        assert type(value) is (int if key in ("metrics_every", "seed") else float), key
    assert written["snapshots"] == 20 and written["steady_fraction"] == 0.5
    assert written["bench"]["N"] == [300] and written["bench"]["steps"] == 2


@pytest.mark.slow
def test_a_config_file_read_after_the_freeze_is_refused(tmp_path):
    """common.smk freezes the config once; a configfile line below it would be ignored."""
    wd = workdir(tmp_path)
    (wd / "config" / "extra.yaml").write_text("extra: {}\n")
    with open(wd / "workflow" / "rules" / "figures.smk", "a") as f:
        f.write('\n\nconfigfile: "config/extra.yaml"\n')
    out = snakemake(wd, "-n", check=False)
    assert out.returncode != 0
    assert "changed after common.smk froze it" in out.stdout + out.stderr


# A bad key in every side study's config: none is read for the quick study.
SIDE_STUDY_BREAKS = {
    "accuracy": lambda c: c["paper"].update(dtt=1e-7),
    "stability": lambda c: c["base"].update(k_rp=12.0),
    "sensitivity": lambda c: c["base"].update(H00=1e5),
    "reproduction": lambda c: c["base"].update(H00=1e5),
}


def test_side_study_configs_are_read_only_when_asked_for(tmp_path):
    """A broken config/sensitivity.yaml (and every other side study's) does not stop a dry
    run of the quick study; it stops `snakemake -n sensitivity`, naming the key."""
    wd = workdir(tmp_path)
    for name, edit in SIDE_STUDY_BREAKS.items():
        path = wd / "config" / f"{name}.yaml"
        cfg = yaml.safe_load(path.read_text())
        edit(cfg[name])
        path.write_text(yaml.safe_dump(cfg, sort_keys=False))
    out = snakemake(wd, "-n")
    counts = job_counts(out.stdout)
    assert counts["simulate"] == 22  # the quick study's two grids
    assert "trajectory" not in counts  # on request only
    assert job_counts(snakemake(wd, "-n", "trajectories").stdout)["trajectory"] == 22
    bad = snakemake(wd, "-n", "sensitivity", check=False)
    assert bad.returncode != 0
    assert ("config/sensitivity.yaml: sensitivity: base.H00: not a simcore parameter (did you mean H0?)"
            in bad.stdout + bad.stderr), bad.stderr[-3000:]


def test_reproduction_dry_run_lists_its_jobs(tmp_path):
    """Every grid an ordinary study (simulate, aggregate, Figs. 4-9), the verdict from all
    of them; the strain grid continues n1380's 2 ms runs (at 1000 1/s it is that run);
    N = 103100 first."""
    out = snakemake(workdir(tmp_path), "-n", "reproduction")
    counts = job_counts(out.stdout)
    # n1380, n10480, strain (its 1000 1/s runs are n1380's), method1380, method10480, formation, n103100
    assert counts["simulate"] == 30 + 10 + 8 + 12 + 2 + 12 + 2
    assert counts["aggregate"] == 7 and counts["figure"] == 7 * 6 and counts["reproduction_report"] == 1
    point = "N~1380/shear_rate~50/force_convention~paper/seed~0"
    assert (f"input: results/reproduction/n1380/runs/{point}/run.nc\n"
            f"    output: results/reproduction/strain/runs/{point}/run.nc") in out.stdout
    assert "results/reproduction/strain/runs/N~1380/shear_rate~1000" not in out.stdout
    assert re.search(r"wildcards: study=reproduction/n103100, point=\S+\n    priority: 5", out.stdout)
    assert "results/quick" not in out.stdout and "config/sensitivity" not in out.stdout


def test_lint_is_clean():
    out = snakemake(REPO, "--lint")
    assert "Congratulations" in out.stdout + out.stderr


def test_paper_grid_dry_run(tmp_path):
    wd = workdir(tmp_path)
    out = snakemake(wd, "-n", "--configfile", "config/paper.yaml")
    counts = job_counts(out.stdout)
    assert counts["simulate"] == 20  # 4 N x 5 shear rates
    assert counts["bench"] == 4
    assert "results/paper/runs/N~1000000/shear_rate~50/run.nc" in out.stdout
    assert "results/quick" not in out.stdout  # --configfile replaces the default study


def test_quick_config(tmp_path):
    config = yaml.safe_load((REPO / "config" / "config.yaml").read_text())
    assert config["study"] == "quick" and not config.get("sweep")
    grids = config["grids"]
    assert {n for g in grids.values() for n in g["sweep"]["N"]} == {1380, 10480}  # Figs. 5, 7, 9 need two N
    assert all(g["sweep"]["force_convention"] == ["si", "paper"] for g in grids.values())
    assert len(grids["n1380"]["sweep"]["shear_rate"]) == 5
    # the accuracy study's choice (docs/accuracy.md): the Rosenbrock-W step at 4x the Heun quick
    # step, far inside its stability map (stable to 32x, results/stability/table_schemes.md)
    fixed = config["fixed"]
    assert fixed["time_scheme"] == "rosenbrock" and float(fixed["dt"]) == 1.6e-6 and config["scale_dt"]
    assert float(fixed["t_end"]) == 2.0e-3
    out = snakemake(workdir(tmp_path), "-n")
    runs = sum(len(g["sweep"]["N"]) * len(g["sweep"]["shear_rate"]) * 2 * len(g["sweep"]["seed"]) for g in grids.values())
    assert job_counts(out.stdout)["simulate"] == runs


@pytest.mark.parametrize("config, names", [
    ({"sweep": {"N": [300], "shear_rat": [1, 2]}}, ["sweep.shear_rat", "did you mean shear_rate"]),
    ({"fixed": {"H0": -5.0}}, ["fixed.H0"]),
    ({"sweep": {"N": [300], "H0": ["5.0e4", "abc"]}}, ["config: sweep.H0[1]: must be a number, got 'abc'"]),
    pytest.param({"fixed": {"dipole_tolerance": "-1.5E-3"}}, ["fixed.dipole_tolerance", "-0.0015"],
                 marks=pytest.mark.slow),
    pytest.param({"fixed": {"N": "1.5e2x"}}, ["fixed.N: must be a number"], marks=pytest.mark.slow),
    pytest.param({"fixed": {"N": 300.5}}, ["fixed.N: must be an integer"], marks=pytest.mark.slow),
    pytest.param({"sensitivity": {"base": {"H0": 1e5}}},  # a side study's keys sit in its own file
                 ["config: (top level): Additional properties are not allowed ('sensitivity' was unexpected)"],
                 marks=pytest.mark.slow),
    pytest.param({"fixed": {"N": 100}}, ["fixed.N", "N >= 245"], marks=pytest.mark.slow),
    pytest.param({"fixed": {"dipole_model": "mutal"}}, ["fixed.dipole_model"], marks=pytest.mark.slow),
    pytest.param({"sweep": {"seed": [0, 1]}, "fixed": {"seed": 2}}, ["fixed.seed", "also swept"], marks=pytest.mark.slow),
    pytest.param({"fixed": {"snapshot_every": 5}}, ["fixed.snapshot_every", "snapshots"], marks=pytest.mark.slow),
    pytest.param({"steady_fraction": 1.5}, ["steady_fraction"], marks=pytest.mark.slow),
    pytest.param({"stduy": "x"}, ["stduy"], marks=pytest.mark.slow),
])
def test_bad_config_names_the_key(tmp_path, config, names):
    wd = workdir(tmp_path, dict({"study": "bad"}, **config))
    out = snakemake(wd, "-n", "--configfile", "study.yaml", check=False)
    assert out.returncode != 0
    message = out.stdout + out.stderr
    for name in names:
        assert name in message, message
    assert not (wd / "results").exists()


def _accepts(schema, value):
    import jsonschema

    return jsonschema.Draft202012Validator(schema).is_valid(value)


def test_schema_documents_simcore_parameters():
    """The study schema refers to the generated parameter definitions (params.schema.yaml,
    `simcore params --schema`) for every settable parameter, and each definition agrees with
    make_params at every bound it states."""
    import simcore

    schemas = REPO / "workflow" / "schemas"
    schema = yaml.safe_load((schemas / "config.schema.yaml").read_text())
    documented = yaml.safe_load((schemas / "params.schema.yaml").read_text())["$defs"]
    settable = set(simcore.SPEC) - {"snapshot_every"}  # set by the workflow's `snapshots`
    assert set(documented) == settable
    for section, items in (("fixed", lambda d: d), ("sweep", lambda d: d["items"])):
        props = schema["properties"][section]["properties"]
        assert set(props) == settable
        for key, d in props.items():
            assert items(d) == {"$ref": f"params.schema.yaml#/$defs/{key}"}, (section, key)
    for key, doc in documented.items():
        prm = simcore.SPEC[key]
        if isinstance(prm.kind, tuple):
            assert doc["enum"] == list(prm.kind) and doc["default"] == prm.default, key
            continue
        assert doc["type"] == {"int": "integer", "float": "number"}[prm.kind], key
        assert float(doc["default"]) == pytest.approx(prm.default), key
        bounds = [(alt, b) for alt in doc.get("anyOf", [doc]) for b in
                  ("minimum", "exclusiveMinimum", "maximum", "exclusiveMaximum") if b in alt]
        for alt, bound in bounds:
            at = alt[bound]
            step = 1 if prm.kind == "int" else 1e-9 * max(abs(at), 1.0)
            for v in (at, at - step, at + step):
                v = int(v) if prm.kind == "int" else float(v)
                assert _accepts(doc, v) == prm.check(v), (key, bound, v)


def _random_box(seed):
    """(rng, h [m], a [m], n, positions (n, 3) [m]): 50-400 particles uniform in a 60 um box."""
    rng = np.random.default_rng(seed)
    h, a = 60e-6, 3.5e-6
    n = int(rng.integers(50, 400))
    return rng, h, a, n, rng.uniform(0, h, (n, 3))


@pytest.mark.parametrize("seed", range(8))
def test_contact_pairs_match_brute_force(seed):
    rng, h, a, n, pos = _random_box(seed)
    pos[: n // 10, 0] = rng.choice([0.0, h * (1 - 1e-12)], n // 10)  # on the periodic faces
    r = 2.2 * a
    np.testing.assert_array_equal(contact_pairs(pos, h, r), contact_pairs_brute(pos, h, r))


@pytest.mark.parametrize("seed", range(4))
def test_simcore_chains_match_networkx(seed):
    rng, h, a, n, pos = _random_box(seed)
    pinned = rng.choice(np.array([-1, 0, 0, 0, 1], np.int8), n)
    pairs = contact_pairs(pos, h, 2.6 * a)
    for got, want in zip(label_chains(n, pairs, pinned), label_chains_networkx(n, pairs, pinned)):
        np.testing.assert_array_equal(got, want)


def test_min_gap_is_the_closest_pair_over_every_frame():
    rng = np.random.default_rng(7)
    h, a = 60e-6, 3.5e-6
    frames = rng.uniform(0, h, (3, 120, 3))
    frames[1, 5] = frames[1, 9] + [h - 1e-7, 0.0, 0.0]  # 1e-7 m apart across the periodic x face
    brute = min(np.sqrt(((simcore.minimum_image(f[:, None] - f[None], h)) ** 2).sum(-1)
                        + np.diag(np.full(120, np.inf))).min() for f in frames)
    assert min_gap(frames, h, a) == pytest.approx(brute / (2 * a), rel=1e-12)


def test_label_chains():
    pairs = np.array([[0, 1], [1, 2], [4, 5]])
    pinned = np.array([1, 0, -1, 0, 1, 0], np.int8)
    chain, size, spanning = label_chains(6, pairs, pinned)
    assert chain.tolist() == [0, 0, 0, -1, 1, 1]
    assert size.tolist() == [3, 2]
    assert spanning.tolist() == [True, False]
