"""The GPU check's result: one JSON document, rewritten after every case, and its Markdown tables.

``gpu_check.json`` keys: ``device`` (dict), ``agreement`` (list of
{name, error, tolerance, ok, ...}), ``timings`` (list of rows), ``physics``
(dict), ``sections`` (section -> {status, seconds, error}), ``mode``
("gpu" or "simulator") and ``ok``: true when the agreement section finished
with every case in tolerance, false when a case failed, null otherwise.
Both files are replaced atomically, so a check killed at any point leaves
the last complete version of each.
"""

from __future__ import annotations

import json
import math
import os

PAPER_TARGET_1E6 = 5e-3  # [s/step]: the project's target for N = 10^6 on an H100


def _clean(x):
    """JSON-safe copy: numpy scalars to Python, NaN and inf to None."""
    if isinstance(x, dict):
        return {str(k): _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    if hasattr(x, "item") and not isinstance(x, (str, bytes)):
        x = x.item()
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


class Report:
    """The check's result, saved to ``out_dir`` after each change."""

    def __init__(self, out_dir, mode):
        self.out_dir = out_dir
        self.data = {"mode": mode, "ok": None, "device": {}, "agreement": [], "timings": [], "physics": {},
                     "sections": {}}

    def _write(self, name, text):
        path = os.path.join(self.out_dir, name)
        tmp = path + ".tmp"
        with open(tmp, "w") as fh:
            fh.write(text)
        os.replace(tmp, path)

    def save(self):
        agree = self.data["agreement"]
        done = self.data["sections"].get("agreement", {}).get("status") == "done"
        if not all(c["ok"] for c in agree):
            self.data["ok"] = False
        else:
            self.data["ok"] = True if (done and agree) else None
        self._write("gpu_check.json", json.dumps(_clean(self.data), indent=1) + "\n")
        self._write("gpu_check.md", markdown(_clean(self.data)))


def _num(x, fmt=".3g"):
    return "-" if x is None or x == "" else format(x, fmt)


def markdown(d):
    """The report as Markdown: device, agreement, timings, physics, sections."""
    out = [f"# GPU check ({d['mode']})", ""]
    verdict = {True: "**all agreement cases in tolerance**", False: "**AGREEMENT FAILED**",
               None: "**incomplete** (the agreement section has not finished)"}
    said = verdict[d["ok"]]
    if d["device"].get("usable") is False:
        said = f"**no usable GPU**: {d['device'].get('reason')}"
    out += [f"Verdict: {said}.", "", "## Device", "", "| key | value |", "| --- | --- |"]
    out += [f"| {k} | {format(v, '.4g') if isinstance(v, float) else v} |" for k, v in d["device"].items()]
    out += ["", "## Agreement: CUDA against the CPU backend (float64) on the same state", "",
            "| case | error | tolerance | ok | note |", "| --- | ---: | ---: | --- | --- |"]
    for c in d["agreement"]:
        out.append(f"| {c['name']} | {_num(c['error'], '.2e')} | {_num(c['tolerance'], '.0e')} | "
                   f"{'ok' if c['ok'] else '**FAIL**'} | {c.get('note', '')} |")
    out += ["", "## Timings: the paper's physics (3 cold sweeps, dt = 5e-8 s, 500 1/s), seconds per step", "",
            "| N | precision | state | s/step (median) | min | max | steps x repeats | GTX 480 s/step | "
            "speed-up | device MB | pairs/s |",
            "| ---: | --- | --- | ---: | ---: | ---: | --- | ---: | ---: | ---: | ---: |"]
    for r in d["timings"]:
        if r.get("error"):
            out.append(f"| {r['N']} | {r['precision']} | {r.get('state', '')} | error: {r['error']} |"
                       " | | | | | | |")
            continue
        out.append(
            f"| {r['N']} | {r['precision']} | {r['state']} | {_num(r['seconds_per_step'], '.4g')} | "
            f"{_num(r['min'], '.4g')} | {_num(r['max'], '.4g')} | {r['steps']} x {r['repeats']} | "
            f"{_num(r.get('paper_gtx480_s'))} | {_num(r.get('speedup_vs_gtx480'), '.1f')} | "
            f"{_num(r['device_MB'], '.0f')} | {_num(r['pairs_per_second'])} |")
    if d.get("largest_N"):
        out.append(f"\nLargest N: {d['largest_N']['N']} ({d['largest_N']['how']}).")
    target = [r for r in d["timings"] if r.get("N") == 10**6 and r.get("seconds_per_step")]
    for r in target:
        meets = "meets" if r["seconds_per_step"] <= PAPER_TARGET_1E6 else "misses"
        out.append(f"\nN = 10^6, {r['precision']}: {r['seconds_per_step'] * 1e3:.2f} ms/step {meets} the "
                   f"{PAPER_TARGET_1E6 * 1e3:.0f} ms target.")
    if d.get("scheme_timings"):
        out += ["", "## Timings: the quick study's settings under the paper's convention, Heun against the "
                "Rosenbrock-W step (float32)", "",
                "| N | scheme | dt [s] | s/step (median) | s per simulated us |", "| ---: | --- | ---: | ---: | ---: |"]
        for r in d["scheme_timings"]:
            if r.get("error"):
                out.append(f"| {r['N']} | {r['scheme']} | {_num(r['dt'])} | error: {r['error']} | |")
                continue
            out.append(f"| {r['N']} | {r['scheme']} | {_num(r['dt'])} | {_num(r['seconds_per_step'], '.4g')} | "
                       f"{_num(r['seconds_per_simulated_us'], '.4g')} |")
    ph = d["physics"]
    out += ["", "## Physics: the quick study's point against the committed CPU result", ""]
    if ph.get("point"):
        out.append(f"Point: {ph['point']}; {ph.get('steps', '?')} steps of dt = {ph.get('dt')} s; "
                   f"steady = mean over the last {ph.get('steady_fraction')} of the run. "
                   f"CPU result read from {ph.get('cpu_file')} with {ph.get('reader')}.")
        out += ["", "| metric | run | steady | std over window | CPU steady | CPU std | (run - CPU) / CPU std |",
                "| --- | --- | ---: | ---: | ---: | ---: | ---: |"]
        for row in ph.get("rows", []):
            out.append(f"| {row['metric']} | {row['run']} | {_num(row['steady'], '.4g')} | {_num(row['std'], '.3g')} | "
                       f"{_num(row.get('cpu_steady'), '.4g')} | {_num(row.get('cpu_std'), '.3g')} | "
                       f"{_num(row.get('diff_over_cpu_std'), '.2f')} |")
        for run, s in ph.get("seconds_per_step", {}).items():
            out.append(f"\n{run}: {_num(s, '.3g')} s/step (CPU result: {_num(ph.get('cpu_seconds_per_step'), '.3g')}).")
    out += ["", "## Sections", "", "| section | status | seconds | error |", "| --- | --- | ---: | --- |"]
    for name, s in d["sections"].items():
        out.append(f"| {name} | {s.get('status')} | {_num(s.get('seconds'), '.1f')} | {s.get('error') or ''} |")
    return "\n".join(out) + "\n"
