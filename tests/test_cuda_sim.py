"""The CUDA backend on numba's CUDA simulator, in a subprocess.

The simulator has to be switched on (NUMBA_ENABLE_CUDASIM=1) before
numba.cuda is first imported, and it must not leak into the rest of the
suite. So the cases live in tests/cuda_sim_cases.py and run once, in a
child interpreter with the variable set; each case is reported here as its
own test. About two minutes on two cores.
"""

import ast
import os
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

HERE = Path(__file__).parent
CASES = HERE / "cuda_sim_cases.py"


def case_names():
    """Names of the test functions in the cases file (without parameters)."""
    tree = ast.parse(CASES.read_text())
    return [n.name for n in tree.body if isinstance(n, ast.FunctionDef) and n.name.startswith("test_")]


@pytest.fixture(scope="module")
def sim_results(request, tmp_path_factory):
    """Run the selected cases under the simulator; {case: [(outcome, text), ...]} and the log."""
    selected = sorted({item.callspec.params["case"] for item in request.session.items
                       if item.module is request.module and hasattr(item, "callspec")})
    xml = tmp_path_factory.mktemp("cudasim") / "cases.xml"
    env = dict(os.environ, NUMBA_ENABLE_CUDASIM="1")
    cmd = [sys.executable, "-m", "pytest", str(CASES), "-q", "-p", "no:cacheprovider",
           f"--junitxml={xml}", "-k", " or ".join(selected)]
    proc = subprocess.run(cmd, cwd=HERE.parent, env=env, capture_output=True, text=True, timeout=1200)
    log = proc.stdout[-6000:] + proc.stderr[-3000:]
    results = {}
    if xml.exists():
        for tc in ET.parse(xml).getroot().iter("testcase"):
            name = tc.get("name").split("[")[0]
            bad = [c for c in tc if c.tag in ("failure", "error")]
            skipped = [c for c in tc if c.tag == "skipped"]
            outcome = "failed" if bad else ("skipped" if skipped else "passed")
            text = "\n".join((c.get("message") or "") + "\n" + (c.text or "") for c in bad + skipped)
            results.setdefault(name, []).append((tc.get("name"), outcome, text))
    return results, log


@pytest.mark.cudasim
@pytest.mark.parametrize("case", case_names())
def test_under_simulator(sim_results, case):
    results, log = sim_results
    if case not in results:
        pytest.fail(f"{case} did not run under the simulator:\n{log}")
    for name, outcome, text in results[case]:
        assert outcome == "passed", f"{name} {outcome}:\n{text}"
