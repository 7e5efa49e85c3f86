"""Study specs (workflow/scripts/studies/spec.py, catalog.py and the side studies'
*_spec.py): names and points split one way, every study's runs from its config
(the committed side studies' runs as their datasets record them), the
reproduction grids, and the specs' read-only, picklable form.

Plain Python on the committed configs, no Snakemake.
"""

import copy
import math
import pickle
import re

import pytest
import xarray as xr
import yaml

import simcore
from studies import catalog
from studies.spec import POINT_PATTERN, ReadOnlyDict, point_name, study_pattern
from studies.validate import StudyConfigError
from test_workflow import REPO


def main(path="config/config.yaml", **changes):
    cfg = dict(yaml.safe_load((REPO / path).read_text()), **changes)
    return catalog.main_spec(catalog.check_main(cfg))


@pytest.fixture(scope="module")
def families():
    return {f: catalog.load_family(f, "auto", root=REPO) for f in catalog.FAMILIES}


def every_spec(spec):
    yield spec
    for part in spec.parts.values():
        yield from every_spec(part)


# ---- names and points -----------------------------------------------------------------

def test_study_and_point_split_one_way(families):
    run = re.compile(rf"results/(?P<study>{study_pattern('quick', catalog.FAMILIES)})/runs/(?P<point>{POINT_PATTERN})"
                     r"/run\.nc")
    search = re.compile(rf"results/(?P<study>{study_pattern('quick', catalog.FAMILIES)})/(?P<point>{POINT_PATTERN})"
                        r"/trials\.csv")
    specs = [main()] + [s for f in families.values() for s in every_spec(f)]
    seen = 0
    for spec in specs:
        for point in spec.points:
            assert "~" in point and "~" not in spec.name
            m = run.fullmatch(f"{spec.results}/runs/{point}/run.nc")
            assert (m["study"], m["point"]) == (spec.name, point)
            if "search" in spec.settings:
                m = search.fullmatch(f"{spec.results}/{point}/trials.csv")
                assert (m["study"], m["point"]) == (spec.name, point)
            seen += 1
    assert seen > 250
    assert not run.fullmatch("results/paper/runs/N~1380/shear_rate~500/run.nc")  # not the main study
    assert not run.fullmatch("results/quick/runs/single/run.nc")


def test_point_names():
    assert point_name({"N": 10480, "shear_rate": 500.0, "dt": 5e-8, "repulsion_Q": "paper_eq15"}) == \
        "N~10480/shear_rate~500/dt~5e-08/repulsion_Q~paper_eq15"
    spec = main(sweep={}, grids={}, fixed={"N": 300, "shear_rate": 200})  # nothing swept: named by N and the shear rate
    assert list(spec.points) == ["N~300/shear_rate~200"] and spec.dims == ("N", "shear_rate")


# ---- the main study ---------------------------------------------------------------------

def test_the_quick_spec():
    spec = main()
    assert spec.name == "quick" and spec.results == "results/quick" and not spec.points
    assert list(spec.parts) == ["n10480", "n1380"]
    n1380, n10480 = spec.part("n1380"), spec.part("n10480")
    assert (n1380.name, n1380.results, len(n1380.points)) == ("quick/n1380", "results/quick/n1380", 20)
    assert len(n10480.points) == 2 and n10480.priority > n1380.priority  # the longest runs first
    assert n1380.dims == ("N", "shear_rate", "force_convention", "seed") and n1380.figures[0] == "fig3"
    si = n1380.points["N~1380/shear_rate~100/force_convention~si/seed~0"]
    paper = n1380.points["N~1380/shear_rate~100/force_convention~paper/seed~0"]
    assert si["time_scheme"] == "rosenbrock" and si["dt"] == 1.6e-6 and si["metrics_every"] == 2
    # the paper's convention: dt / 13, a sample at the same times (simcore.model.timescales.aligned_dt)
    assert paper["dt"] == pytest.approx(1.6e-6 / 13, rel=1e-15) and paper["metrics_every"] == 26
    assert si["snapshot_every"] == 1250 and si["backend"] == "auto"
    # the parameters common to every run (the aggregated datasets' attributes): dt, the sampling and
    # the snapshots differ between the conventions
    assert list(n1380.fixed) == [k for k in si if k not in ("N", "shear_rate", "force_convention", "seed")
                                 and si[k] == paper[k]]
    assert n10480.final_state_points()[0] == "N~10480/shear_rate~500/force_convention~si/seed~0"
    assert spec.settings["bench"]["N"] == [1380, 10480]


def test_a_main_study_may_not_take_a_side_studys_name():
    with pytest.raises(StudyConfigError, match="study: 'sensitivity' is a side study's name"):
        main(study="sensitivity")


# ---- the side studies, as their committed datasets hold them ---------------------------

def test_the_sensitivity_runs_are_those_of_its_datasets(families):
    spec = families["sensitivity"]
    rows = simcore.read_csv(str(REPO / "results/sensitivity/table.csv"))
    later = {"force_convention", "topology", "backend", "time_scheme", "implicit_range", "implicit_tolerance",
             "implicit_iterations", "skin"}  # parameters newer than the datasets; the profile's backend
    for name, part in spec.parts.items():
        if name == "stability":
            assert sorted(part.points) == ["repulsion_Q~contact", "repulsion_Q~paper_eq15"]
            continue
        with xr.open_dataset(REPO / f"results/sensitivity/{name}/summary.nc") as ds:
            assert ds.attrs["study"] == part.name and tuple(ds.sizes)[:len(part.dims)] == part.dims
            recorded = {k: v for k, v in ds.attrs.items() if k in simcore.SPEC}
        # a sweep with one value (seeds: [0]) was an attribute too
        assert set(recorded) - later - set(part.sweep) == set(part.fixed) - later
        for key in set(part.fixed) - later:
            assert str(part.fixed[key]) == str(recorded[key]), (name, key)
        mine = [r for r in rows if r["knob"] == name]
        assert len(mine) == len(part.points)
        for r, (point, prm) in zip(mine, part.points.items()):
            assert float(r["dt"]) == prm["dt"] and int(r["steps"]) == round(prm["t_end"] / prm["dt"]), point
    # a knob's run at the base values is the base's run: made once
    h0 = spec.part("H0")
    assert h0.run_file("H0~100000/seed~0") == "results/sensitivity/base/runs/seed~0/run.nc"
    assert "H0~100000/seed~0" not in h0.own_points() and "H0~400000/seed~0" in h0.own_points()
    assert h0.points["H0~400000/seed~0"]["dt"] == pytest.approx(2.5e-8)


def test_the_accuracy_runs_are_those_of_its_dataset(families):
    spec = families["accuracy"]
    with xr.open_dataset(REPO / "results/accuracy/accuracy.nc") as ds:
        ds.load()
    recorded = {(str(c), str(v)) for c in ds["case"].values for v in ds["variant"].values
                if float(ds["span"].sel(case=c, variant=v)) > 0}
    mine = {(c["case"], c["variant"]): p for p, c in spec.coords.items()}
    assert set(mine) == recorded
    for case, variant in recorded:
        prm = spec.points[mine[(case, variant)]]
        sel = ds.sel(case=case, variant=variant)
        scale = spec.settings["cases"][case].get("time_scale", 1)  # the dataset's time axis: the run's x scale
        assert float(sel["dt"]) == prm["dt"], (case, variant)
        assert float(sel["span"]) == pytest.approx(prm["t_end"] * scale, rel=1e-12), (case, variant)
    ref = "case~n1380_g0/variant~reference"
    assert spec.priority_of(ref) > spec.priority_of("case~n1380_g0/variant~paper")
    assert spec.run("case~n1380_g0/variant~perturbed").perturb == 1e-6
    assert spec.run(ref).keep_frames_until == spec.settings["trajectory_time"]


def test_the_stability_settings_are_those_of_its_trials(families):
    spec = families["stability"]
    rows = simcore.read_csv(str(REPO / "results/stability/trials.csv"))
    keys = list(spec.settings["settings"])
    recorded = list(dict.fromkeys(tuple(r[k] for k in keys) for r in rows))
    search = spec.part("search")
    assert [tuple(str(c[k]) for k in keys) for c in search.coords.values()] == recorded
    assert search.points["precision~float64/dipoles~mutual3/k_rep~20/shear_rate~500"]["dipole_iterations"] == 3
    chains = spec.part("chains")
    assert list(chains.points) == [f"state~{s}" for s in spec.settings["spectral"]["chain_states"]]


# ---- the reproduction study -------------------------------------------------------------

def test_the_reproduction_grids(families):
    spec = families["reproduction"]
    paper_rates = yaml.safe_load((REPO / "config/paper.yaml").read_text())["sweep"]["shear_rate"]
    quick = catalog.check_main(yaml.safe_load((REPO / "config/config.yaml").read_text()))["fixed"]
    base = spec.settings["base"]
    # the quick study's settings (N swept there)
    assert set(base) ^ set(quick) == {"N"}
    assert {k: v for k, v in base.items() if k in quick} == {k: v for k, v in quick.items() if k in base}
    assert base["topology"] == "on" and base["checkpoint_every"] > 0 and spec.settings["snapshots"] == "first_last"
    grids = spec.parts
    assert list(grids) == ["n1380", "n10480", "strain", "method1380", "method10480", "formation", "n103100"]
    assert {g: len(p.points) for g, p in grids.items()} == {"n1380": 30, "n10480": 10, "strain": 10, "method1380": 12,
                                                           "method10480": 2, "formation": 12, "n103100": 2}
    for name in ("n1380", "n10480", "strain", "n103100"):
        grid = grids[name]
        assert list(grid.sweep["shear_rate"]) == paper_rates or grid.name.endswith("n103100")
        assert "force_convention" in grid.dims and grid.figures == ("fig4", "fig5", "fig6", "fig7", "fig8", "fig9")
        for point, prm in grid.points.items():
            n = 13 if prm["force_convention"] == "paper" else 1  # aligned_dt: ceil(4 pi)
            assert prm["dt"] == pytest.approx(1.6e-6 / n, rel=1e-15) and prm["metrics_every"] == 2 * n, point
            assert prm["topology"] == "on" and prm["far_every"] == 8 and prm["time_scheme"] == "rosenbrock"
    for point, prm in grids["method1380"].points.items():  # the paper's own method: no scaling
        assert (prm["dt"], prm["time_scheme"], prm["dipole_iterations"], prm["moment_init"], prm["far_every"],
                prm["metrics_every"]) == (5e-8, "heun", 3, "cold", 1, 20), point
    for point, prm in grids["formation"].points.items():  # a sample every 1 us under both conventions
        assert prm["dt"] == 2.5e-7 and prm["metrics_every"] == 4, point
    assert grids["n103100"].priority > max(g.priority for g in grids.values() if g is not grids["n103100"])
    assert [c["force_convention"] for c in grids["n103100"].coords.values()] == ["si", "paper"]


def test_the_strain_grid_continues_the_2_ms_runs(families):
    n1380, strain = families["reproduction"].part("n1380"), families["reproduction"].part("strain")
    for point, prm in strain.points.items():
        rate = prm["shear_rate"]
        assert prm["t_end"] == pytest.approx(max(2e-3, 2.0 / rate), rel=1e-12), point
        old = n1380.points[point]
        if rate == 1000:  # 2 ms is strain 2 already: the 2 ms run itself
            assert strain.run_file(point) == n1380.run_file(point) and point not in strain.continues
            continue
        assert strain.continues[point] == n1380.run_file(point) == strain.run(point).continues
        # what simcore's continuation needs: the same run but for t_end (and the frames every 2 ms)
        assert {k: v for k, v in prm.items() if k != "t_end"} == {k: v for k, v in old.items() if k != "t_end"}
        steps = round(prm["t_end"] / prm["dt"])
        assert steps % prm["metrics_every"] == 0 and old["snapshot_every"] == round(2e-3 / prm["dt"])
    assert strain.points["N~1380/shear_rate~50/force_convention~paper/seed~0"]["t_end"] == pytest.approx(0.04)


def test_a_continued_grid_must_match_the_one_it_continues(tmp_path):
    (tmp_path / "config").mkdir()
    cfg = yaml.safe_load((REPO / "config/reproduction.yaml").read_text())
    cfg["reproduction"]["grids"]["strain"]["sweep"]["seed"] = [5]
    (tmp_path / "config/reproduction.yaml").write_text(yaml.safe_dump(cfg, sort_keys=False))
    with pytest.raises(StudyConfigError, match="grids.strain.continues: grid n1380 has no run .*seed~5 to continue"):
        catalog.load_family("reproduction", "auto", root=tmp_path)


# ---- the spec as data -------------------------------------------------------------------

def test_specs_are_read_only_and_pickle_as_plain_data(families):
    spec = families["sensitivity"].part("H0")
    with pytest.raises(TypeError, match="read-only"):
        spec.points["H0~400000/seed~0"]["dt"] = 1.0
    with pytest.raises(Exception):
        spec.name = "other"
    again = pickle.loads(pickle.dumps(spec))
    assert again == spec and type(again.points) is dict and not isinstance(again.points, ReadOnlyDict)
    run = spec.run("H0~400000/seed~0")
    assert pickle.loads(pickle.dumps(run)) == run and repr(run) == repr(copy.deepcopy(run))
    with pytest.raises(StudyConfigError, match="has no part 'H1'"):
        families["sensitivity"].part("H1")
    assert math.isclose(run.params["dt"], 2.5e-8)


def test_the_validator_fills_in_what_snakemake_fills_in():
    """studies.validate checks against the schemas as snakemake.utils.validate does (the same
    defaults, in the same order), its references resolved once."""
    from snakemake.utils import validate as snakemake_validate

    from studies import validate

    for path, key, name in (("config/config.yaml", None, "config.schema.yaml"),
                            ("config/sensitivity.yaml", "sensitivity", "sensitivity.schema.yaml")):
        raw = yaml.safe_load((REPO / path).read_text())
        raw = raw[key] if key else raw
        schema = validate.load_schema(name)
        ours = validate.normalise("x", "", raw, schema, schema)
        theirs = copy.deepcopy(ours)
        validate.check_schema("x", ours, name)
        snakemake_validate(theirs, str(validate.SCHEMAS / name))
        assert ours == theirs and list(ours) == list(theirs), path
    with pytest.raises(StudyConfigError, match=r"^x: fixed.H0: -5.0 is less than or equal to the minimum of 0.0$"):
        validate.check_schema("x", {"fixed": {"H0": -5.0}}, "config.schema.yaml")
