#!/usr/bin/env python3
"""Round-trip latency of steps from Python, back to back.

Two figures per run: ``step`` is the whole public call (encode the request, shared-memory
round trip, decode the result into numpy arrays), ``call`` the raw round trip with a
prebuilt wire request and no decoding; their difference is the client's Python overhead.
The server's own compute time (``solve_ns``) is shown for comparison.

Start a server first (a release build for representative numbers:
``cargo build --release -p ikd-cli && target/release/ikd serve --instance tr400=tr400``);
then ``python latency.py`` (``--help`` for the options). ``--json PATH`` writes the raw samples
(ns) as one JSON object instead (``-``: to stdout), for ``ikd bench``'s Python rows, which take
their percentiles as the bench takes every other.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import time

import ikd
from ikd import wire

Q = (0.0, -0.1, 0.1, -0.1, math.pi / 2 - 0.4)
DX = (0.0, 0.0, 0.0, 0.0007, 0.0017)


def configuration(described):
    """The TR400 start and step of the paper for a TR400; for any other robot a point a fifth
    of the way from the middle of each joint's range to its upper limit (0.2 for an unlimited
    joint: clear of the q = 0 wrist singularity of most arms) and a small step in every row."""
    if described.profile == "tr400":
        return Q, DX
    q = [
        (j.lower + j.upper) / 2 + (j.upper - j.lower) / 10
        if math.isfinite(j.lower) and math.isfinite(j.upper)
        else 0.2
        for j in described.joints
    ]
    return q, [1e-4] * described.n_rows


def percentiles(samples_ns):
    s = sorted(samples_ns)

    def at(p):
        return s[min(len(s) - 1, int(p / 100 * len(s)))] / 1e3

    return {"p50": at(50), "p90": at(90), "p99": at(99), "p99.9": at(99.9), "max": s[-1] / 1e3}


def show(label, samples_ns):
    figures = "  ".join(f"{k} {v:8.1f}" for k, v in percentiles(samples_ns).items())
    print(f"{label:<6} µs  {figures}")


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--instance", default="tr400")
    p.add_argument("--config", help="iceoryx2 config of the server's namespace")
    p.add_argument("--steps", type=int, default=10_000)
    p.add_argument("--warmup", type=int, default=500)
    p.add_argument("--wait", default="hybrid", choices=["spin", "event", "hybrid"])
    p.add_argument("--spin-us", type=float, default=50.0, help="polling time of hybrid")
    p.add_argument("--json", metavar="PATH", help="write the samples (ns) as JSON ('-': stdout)")
    args = p.parse_args()

    clock = time.perf_counter_ns
    with ikd.Client(
        args.instance, timeout=1.0, config=args.config, wait=args.wait, spin=args.spin_us * 1e-6
    ) as client:
        q, dx = configuration(client.describe())
        step_ns, solve_ns = [], []
        for k in range(args.warmup + args.steps):
            start = clock()
            result = client.step(q, dx)
            elapsed = clock() - start
            if k >= args.warmup:
                step_ns.append(elapsed)
                solve_ns.append(result.solve_ns)

        request = wire.StepRequest(
            version=wire.PROTOCOL_VERSION, n_joints=len(q), n_rows=len(dx)
        )
        request.q[: len(q)], request.dx[: len(dx)] = q, dx
        call_ns = []
        for k in range(args.warmup + args.steps):
            start = clock()
            client.call(request)
            elapsed = clock() - start
            if k >= args.warmup:
                call_ns.append(elapsed)

    if args.json:
        samples = {
            "instance": args.instance,
            "wait": args.wait,
            "spin_us": args.spin_us,
            "step_ns": step_ns,
            "call_ns": call_ns,
            "solve_ns": solve_ns,
        }
        if args.json == "-":
            print(json.dumps(samples))
        else:
            with open(args.json, "w") as out:
                json.dump(samples, out)
        return 0
    print(f"{args.steps} steps of '{args.instance}', wait={args.wait}")
    show("step", step_ns)
    show("call", call_ns)
    show("solve", solve_ns)
    overhead = statistics.median(step_ns) - statistics.median(call_ns)
    print(f"client overhead (median step - median call): {overhead / 1e3:.1f} µs")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
