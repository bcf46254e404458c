"""The examples run against a real server (so they cannot rot) and do what they claim."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def run_example(name, *args):
    done = subprocess.run(
        [sys.executable, str(EXAMPLES / name), *args],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    return done.stdout


def test_teleop_passes_through_the_wrist_singularity(server):
    out = run_example("teleop.py", "--config", server.namespace.config, "--fast")
    summary = out.strip().splitlines()[-1]
    assert summary.startswith("q5 passed pi/2"), summary
    # Near σ̂ = 0 the damping reaches λmax = 0.15 and the weight w_min = 0.01.
    assert float(re.search(r"highest lambda ([\d.]+)", summary).group(1)) > 0.149
    assert float(re.search(r"lowest w ([\d.]+)", summary).group(1)) < 0.02
    assert "inside" in out  # rows printed inside the singular region


def test_latency_reports_percentiles(server):
    out = run_example(
        "latency.py", "--config", server.namespace.config, "--steps", "300", "--warmup", "20"
    )
    assert "step" in out and "p99" in out and "client overhead" in out


def test_latency_prints_json_for_the_bench(server):
    out = run_example(
        "latency.py", "--config", server.namespace.config, "--steps", "200", "--warmup", "10",
        "--wait", "event", "--json", "-",
    )
    samples = json.loads(out)
    assert (samples["instance"], samples["wait"]) == ("tr400", "event")
    for name in ("step_ns", "call_ns", "solve_ns"):
        assert len(samples[name]) == 200, name
        assert all(isinstance(ns, int) and ns > 0 for ns in samples[name]), name
    # A round trip contains the server's solve.
    assert sorted(samples["step_ns"])[100] > sorted(samples["solve_ns"])[100]
