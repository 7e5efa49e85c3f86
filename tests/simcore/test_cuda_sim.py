"""The CUDA backend on numba's CUDA simulator, in a subprocess.

The simulator has to be switched on (NUMBA_ENABLE_CUDASIM=1) before
numba.cuda is first imported, and it must not leak into the rest of the
suite. So the cases live in tests/simcore/cuda_sim_cases.py and run once, in a
child interpreter with the variable set; each case is reported here as its
own test. Two children share the cases. The default set runs the FAST
cases (simcore.evaluate on cuda against cpu); the rest are marked slow.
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


# the two longest cases (the paper's settings in two precisions, the quick study's over 24
# steps) go to the first child, everything else to the second
FIRST_CHILD = ("test_steps_match_cpu", "test_quick_study_float64_matches_cpu")


def _run_children(groups, tmp):
    """Run each group of cases in its own simulator child, concurrently; junit files and logs."""
    env = dict(os.environ, NUMBA_ENABLE_CUDASIM="1")
    procs = []
    for k, names in enumerate(groups):
        xml = tmp / f"cases{k}.xml"
        cmd = [sys.executable, "-m", "pytest", str(CASES), "-q", "-p", "no:cacheprovider",
               f"--junitxml={xml}", "-k", " or ".join(names)]
        procs.append((xml, subprocess.Popen(cmd, cwd=HERE.parents[1], env=env, text=True,
                                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT)))
    out = []
    for xml, proc in procs:
        log, _ = proc.communicate(timeout=1200)
        out.append((xml, log[-6000:]))
    return out


@pytest.fixture(scope="module")
def sim_results(request, tmp_path_factory):
    """Run the selected cases under the simulator; {case: [(name, outcome, text), ...]} and the logs.

    Two children share the work (the machines here have two cores).
    """
    selected = sorted({item.callspec.params["case"] for item in request.session.items
                       if item.module is request.module and hasattr(item, "callspec")})
    groups = [[n for n in selected if n in FIRST_CHILD], [n for n in selected if n not in FIRST_CHILD]]
    runs = _run_children([g for g in groups if g], tmp_path_factory.mktemp("cudasim"))
    results, logs = {}, []
    for xml, log in runs:
        logs.append(log)
        if not xml.exists():
            continue
        for tc in ET.parse(xml).getroot().iter("testcase"):
            name = tc.get("name").split("[")[0]
            bad = [c for c in tc if c.tag in ("failure", "error")]
            skipped = [c for c in tc if c.tag == "skipped"]
            outcome = "failed" if bad else ("skipped" if skipped else "passed")
            text = "\n".join((c.get("message") or "") + "\n" + (c.text or "") for c in bad + skipped)
            results.setdefault(name, []).append((tc.get("name"), outcome, text))
    return results, "\n".join(logs)


# the default set runs these cases (a few seconds each); the rest are slow
FAST = ("test_evaluate_matches_cpu",)


@pytest.mark.cudasim
@pytest.mark.parametrize("case", [name if name in FAST else pytest.param(name, marks=pytest.mark.slow)
                                  for name in case_names()])
def test_under_simulator(sim_results, case):
    results, log = sim_results
    if case not in results:
        pytest.fail(f"{case} did not run under the simulator:\n{log}")
    for name, outcome, text in results[case]:
        assert outcome == "passed", f"{name} {outcome}:\n{text}"
