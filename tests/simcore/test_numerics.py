"""The numerics id: versions that share it give bit-identical runs on one machine
(docs/numerics.md, docs/guarantees.md).

The golden trajectory (tests/simcore/golden_trajectory.py) is hashed and compared with
the hash recorded for this numerics id and this CPU in tests/simcore/golden/numerics.json.
A change of the kernels' floating-point behaviour must change NUMERICS_ID,
record the new hash and say why in docs/numerics.md.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

import simcore
from golden_trajectory import CONFIG, ROSENBROCK_CONFIG, cpu_name, golden_hash

HERE = Path(__file__).resolve().parent
TABLE = json.loads((HERE / "golden" / "numerics.json").read_text())


@pytest.fixture(scope="module")
def golden():
    return simcore.run(CONFIG)


def test_every_run_file_names_its_numerics_and_source(golden):
    assert golden.attrs["numerics_id"] == simcore.NUMERICS_ID
    assert len(golden.attrs["simcore_source_hash"]) == 64
    assert golden.attrs["simcore_version"] == simcore.__version__


def test_the_numerics_id_has_a_changelog_entry():
    log = (HERE.parents[1] / "docs" / "numerics.md").read_text()
    assert f"## {simcore.NUMERICS_ID}" in log
    assert simcore.NUMERICS_ID in TABLE


def checkout_env():
    """The environment of a child interpreter that imports this checkout's simcore: its
    working directory (tests/simcore) starts sys.path, so the repository goes on PYTHONPATH,
    or the child would run whichever simcore is installed."""
    root = str(HERE.parents[1])
    return dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, [root, os.environ.get("PYTHONPATH")])))


GOLDEN_IN_A_NEW_PROCESS = ("import simcore; from golden_trajectory import CONFIG, golden_hash; "
                           "print(golden_hash(simcore.run(CONFIG)))")


def recorded_hashes(entry):
    """{scheme: hash} of a table entry (n1, n2 recorded the Heun trajectory alone)."""
    return entry if isinstance(entry, dict) else {"heun": entry}


def test_the_golden_trajectory_matches_this_numerics_id(golden):
    """On a CPU with a recorded hash: that hash (the Heun trajectory, and from n3 on the
    Rosenbrock-W one). On another CPU (whose bits may differ from every recorded one) what still
    holds there: the run names a recorded numerics id, and a second run, in a new process, gives the
    same bits; the hash to record is printed."""
    assert golden.attrs["numerics_id"] in TABLE
    recorded = TABLE[simcore.NUMERICS_ID]
    cpu = cpu_name()
    got = {"heun": golden_hash(golden), "rosenbrock": golden_hash(simcore.run(ROSENBROCK_CONFIG))}
    if cpu in recorded:
        assert got == recorded_hashes(recorded[cpu])
        return
    res = subprocess.run([sys.executable, "-c", GOLDEN_IN_A_NEW_PROCESS], cwd=HERE, env=checkout_env(),
                         capture_output=True, text=True, timeout=900)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == got["heun"]
    print(f"no golden hash of numerics {simcore.NUMERICS_ID} recorded for CPU {cpu}: record "
          f'"{cpu}": {got} in tests/simcore/golden/numerics.json')


@pytest.mark.slow
def test_a_cache_load_gives_the_bits_of_a_fresh_compile(tmp_path):
    """The same hash in a process that compiled the kernels and in one that loaded them
    from the cache (a non-inlined fastmath helper once bound differently in the two)."""
    env = dict(checkout_env(), SIMCORE_CACHE_DIR=str(tmp_path / "c"))
    code = "import simcore; from golden_trajectory import CONFIG, golden_hash; print(golden_hash(simcore.run(CONFIG)))"
    out = [subprocess.run([sys.executable, "-c", code], cwd=HERE, env=env, capture_output=True, text=True,
                          timeout=900) for _ in range(2)]
    for res in out:
        assert res.returncode == 0, res.stderr
    assert out[0].stdout == out[1].stdout
