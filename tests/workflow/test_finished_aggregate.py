"""workflow/scripts/finished_aggregate.py: the largest complete sub-grid of a study's runs."""

import finished_aggregate as fa
from studies.spec import StudySpec


def grid_spec():
    rates, conventions = [50.0, 100.0, 200.0], ["si", "paper"]
    points, coords = {}, {}
    for r in rates:
        for c in conventions:
            name = f"shear_rate~{r:g}/force_convention~{c}"
            points[name], coords[name] = {"N": 300, "shear_rate": r, "force_convention": c}, \
                {"shear_rate": r, "force_convention": c}
    return StudySpec("reproduction/x", points=points, coords=coords,
                     sweep={"shear_rate": rates, "force_convention": conventions})


def test_keeps_the_largest_grid_whose_runs_all_exist():
    spec = grid_spec()
    done = {spec.run_file(p) for p in spec.points} - {spec.run_file("shear_rate~100/force_convention~paper")}
    keep = fa.largest_complete(spec, done.__contains__)
    # dropping 100 1/s keeps 4 runs; dropping the paper convention keeps 3
    assert keep == {"shear_rate": [50.0, 200.0], "force_convention": ["si", "paper"]}


def test_every_run_there_keeps_the_whole_sweep_and_none_gives_none():
    spec = grid_spec()
    files = {spec.run_file(p) for p in spec.points}
    assert fa.largest_complete(spec, files.__contains__) == {k: list(v) for k, v in spec.sweep.items()}
    assert fa.largest_complete(spec, lambda f: False) is None


def test_a_partial_dataset_names_its_full_sweep(tmp_path):
    import numpy as np
    import xarray as xr
    path = tmp_path / "summary.nc"
    xr.Dataset({"x": (("shear_rate",), np.arange(2.0))}, coords={"shear_rate": [50.0, 200.0]}).to_netcdf(path)
    fa.mark_partial([str(path)], "reproduction/x (shear_rate: [50.0, 100.0, 200.0])")
    with xr.open_dataset(path) as ds:
        assert ds.attrs["partial_of"] == "reproduction/x (shear_rate: [50.0, 100.0, 200.0])"
        np.testing.assert_array_equal(ds["x"].values, [0.0, 1.0])
