"""Continuing a run across source edits (simcore/runs/replay.py), with real edits of a copy of the
package: an edit that keeps every bit continues and gives the uninterrupted run; an edit that
changes the physics by one part in 10^12 is refused, although the numerics id is unchanged.

Each edited copy compiles cold (about a minute on the project's 2-core machines): slow.
"""

import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
import yaml

import simcore
from test_cache import edit, env_for
from test_continuation import BASE, LONG, SHORT, same_run

REPO = Path(__file__).resolve().parents[2]
pytestmark = pytest.mark.slow

RENAME = ("contact_exp", "contact_decay")  # a pair formula's name, in every file that calls it
SCALE = ("inv_r4 = inv_r2 * inv_r2", "inv_r4 = inv_r2 * inv_r2 * (1.0 + 1e-12)")  # the dipole force


def edited_copy(root: Path, kind: str) -> Path:
    shutil.copytree(REPO / "simcore", root / "simcore", ignore=shutil.ignore_patterns("__pycache__"))
    if kind == "rename":
        for path in (root / "simcore").rglob("*.py"):
            text = path.read_text()
            if RENAME[0] in text:
                path.write_text(text.replace(*RENAME))
    else:
        edit(root / "simcore" / "model" / "pairs.py", *SCALE)
    return root


@pytest.fixture(scope="module")
def copies(tmp_path_factory):
    """The two edited packages, each with its cache compiled once (one short run)."""
    out = {}
    for kind in ("rename", "scale"):
        root = edited_copy(tmp_path_factory.mktemp(kind), kind)
        cfg = root / "warm.yaml"
        cfg.write_text(yaml.safe_dump(dict(BASE, t_end=2 * BASE["dt"])))
        res = cli(root, "run", str(cfg), "--out", str(root / "warm.nc"), "--quiet")
        assert res.returncode == 0, res.stderr
        out[kind] = root
    return out


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """This build's short run (as a file, with a checkpoint at step 6) and its long run."""
    d = tmp_path_factory.mktemp("runs")
    short = simcore.run(dict(BASE, t_end=SHORT * BASE["dt"], checkpoint_every=6), checkpoint=str(d / "short.ckpt"))
    short.to_netcdf(d / "short.nc")
    direct = simcore.run(dict(BASE, t_end=LONG * BASE["dt"]))
    return d, direct


def cli(root, *args):
    return subprocess.run([sys.executable, "-m", "simcore", *args], cwd=root, env=env_for(root),
                          capture_output=True, text=True, timeout=900)


def long_config(root):
    cfg = root / "long.yaml"
    cfg.write_text(yaml.safe_dump(dict(BASE, t_end=LONG * BASE["dt"], checkpoint_every=6)))
    return str(cfg)


def test_the_copies_are_other_builds(copies):
    builds = {kind: subprocess.run([sys.executable, "-c", "from simcore import cache; print(cache.active().build_hash)"],
                                   cwd=root, env=env_for(root), capture_output=True, text=True).stdout.strip()
              for kind, root in copies.items()}
    assert len({*builds.values(), simcore.cache.active().build_hash}) == 3


def test_a_finished_run_extended_by_a_renaming_build_equals_the_long_run(copies, runs):
    d, direct = runs
    out = d / "renamed.nc"
    res = cli(copies["rename"], "run", long_config(copies["rename"]), "--continue", str(d / "short.nc"),
              "--out", str(out), "--quiet")
    assert res.returncode == 0, res.stderr
    assert "reproduced the last interval" in res.stderr, res.stderr
    with xr.open_dataset(out) as got:
        got = got.load()
    same_run(got, direct)
    builds = got.attrs["simcore_builds"].split("; ")
    assert len(builds) == 2 and builds[0].startswith("from step 0: build ")
    assert builds[1].startswith(f"from step {SHORT}: build ") and builds[0][20:] != builds[1][len(f"from step {SHORT}: build "):]


def test_a_checkpoint_resumed_by_a_renaming_build_equals_the_uninterrupted_run(copies, runs, tmp_path):
    d, direct = runs
    ckpt = tmp_path / "long.nc.ckpt"
    shutil.copy(d / "short.ckpt", ckpt)  # the short run's checkpoint at step 6
    out = tmp_path / "long.nc"
    res = cli(copies["rename"], "run", long_config(copies["rename"]), "--out", str(out), "--quiet")
    assert res.returncode == 0, res.stderr
    assert "reproduced the last interval" in res.stderr and "at step 6" in res.stderr, res.stderr
    with xr.open_dataset(out) as got:
        got = got.load()
    same_run(got, direct)
    assert got.attrs["resumed_from_step"] == 6


def test_a_physics_edit_is_refused_whatever_the_numerics_id_says(copies, runs, tmp_path):
    d, _ = runs
    root = copies["scale"]
    out = tmp_path / "scaled.nc"
    res = cli(root, "run", long_config(root), "--continue", str(d / "short.nc"), "--out", str(out), "--quiet")
    assert res.returncode == 2, res.stderr
    assert "does not reproduce it" in res.stderr and ("backend." in res.stderr or "sample " in res.stderr), res.stderr
    stored = xr.open_dataset(d / "short.nc").attrs["simcore_build_hash"][:16]
    assert stored in res.stderr and not out.exists()
    # a checkpoint of the same run is not used: the run starts afresh, as with any unusable checkpoint
    ckpt = tmp_path / "long.nc.ckpt"
    shutil.copy(d / "short.ckpt", ckpt)
    res = cli(root, "run", long_config(root), "--out", str(tmp_path / "long.nc"), "--quiet")
    assert res.returncode == 0, res.stderr
    assert "not used" in res.stderr and "does not reproduce it" in res.stderr, res.stderr
    with xr.open_dataset(tmp_path / "long.nc") as got:
        assert got.attrs["resumed_from_step"] == 0
        assert not np.array_equal(got["stress"].values, runs[1]["stress"].values)
