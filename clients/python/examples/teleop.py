#!/usr/bin/env python3
"""Joystick-style teleoperation of the TR400 through its wrist singularity, at 100 Hz.

The paper's experiment (docs/method.md, "The TR400 experiment"): from
q = (0, -0.1, 0.1, -0.1, pi/2 - 0.4) the operator holds the command
xdot = (0, 0, 0, 0.07, 0.17) (rotation about the tool's y and z axes), which drives joint 5
through q5 = pi/2, where cos q5 = 0 and the wrist is singular. Every 10 ms the loop asks the
server for one weighted DLS step for dx = xdot * dt and integrates q += dq itself, as a
controller sending joint set-points would. It prints the singularity estimate sigma_hat, the
damping lambda and the variable task weight w: inside the singular region (sigma_hat <
epsilon = 0.2) lambda rises and w falls smoothly, and q5 passes pi/2 without a jump.

Start a server first, e.g. ``target/debug/ikd serve --instance tr400=tr400``; then
``python teleop.py`` (``--help`` for the options; ``--weighted "lin y base" --w-min 0.1`` is
the paper's W1, ``--mode dls`` its unweighted DLS).
"""

from __future__ import annotations

import argparse
import math
import time

import ikd

PERIOD = 0.01  # the TR400's 100 Hz interface
Q0 = (0.0, -0.1, 0.1, -0.1, math.pi / 2 - 0.4)
STILL = (0.0, 0.0, 0.0, 0.0, 0.0)
PUSH = (0.0, 0.0, 0.0, 0.07, 0.17)  # the paper's step command (m/s, rad/s)


def script(push_seconds: float):
    """The scripted stick: rest, push the command, release. Yields (t, xdot) per period."""
    segments = [(0.2, STILL), (push_seconds, PUSH), (0.2, STILL)]
    t = 0.0
    for duration, xdot in segments:
        for _ in range(round(duration / PERIOD)):
            yield t, xdot
            t += PERIOD


def parse_args():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--instance", default="tr400", help="served TR400 instance")
    p.add_argument("--config", help="iceoryx2 config of the server's namespace")
    p.add_argument("--seconds", type=float, default=4.5, help="how long the stick is pushed")
    p.add_argument("--every", type=int, default=10, help="print every N-th period")
    p.add_argument("--fast", action="store_true", help="do not pace the loop at 100 Hz")
    p.add_argument("--mode", help="override the profile's mode (pinv, dls, wdls)")
    p.add_argument("--w-min", type=float, help="override w_min")
    p.add_argument("--weighted", action="append", help="task row whose weight varies (label)")
    return p.parse_args()


def main() -> int:
    args = parse_args()
    overrides = {"mode": args.mode, "w_min": args.w_min, "weighted": args.weighted}
    q = list(Q0)
    # A missed period is the controller's problem, not a reason to wait longer than one.
    with ikd.Client(args.instance, timeout=PERIOD, config=args.config) as arm:
        task = arm.describe(timeout=1.0).task
        print(f"instance {args.instance}: task {', '.join(task)}")
        print(f"{'t':>5}  {'q5':>8}  {'sigma_hat':>9}  {'lambda':>7}  {'w':>6}  region")
        lowest_sigma, highest_lambda, lowest_w, fastest = math.inf, 0.0, 1.0, 0.0
        missed = late = 0
        next_tick = time.perf_counter()
        for k, (t, xdot) in enumerate(script(args.seconds)):
            dx = [v * PERIOD for v in xdot]
            try:
                r = arm.step(q, dx, **overrides)
            except (ikd.IkdTimeoutError, ikd.NoServerError) as e:
                missed += 1  # hold position for this period, as a servo loop would
                print(f"{t:5.2f}  no step this period: {e}")
            else:
                q = [qi + dqi for qi, dqi in zip(q, r.dq)]
                w = min(r.weights)
                lowest_sigma = min(lowest_sigma, r.sigma_hat)
                highest_lambda = max(highest_lambda, r.lambda_)
                lowest_w = min(lowest_w, w)
                fastest = max(fastest, max(abs(d) for d in r.dq) / PERIOD)
                if k % args.every == 0:
                    region = "inside" if r.in_singular_region else ""
                    print(
                        f"{t:5.2f}  {q[4]:8.4f}  {r.sigma_hat:9.4f}  {r.lambda_:7.4f}  "
                        f"{w:6.4f}  {region}"
                    )
            if not args.fast:
                next_tick += PERIOD
                pause = next_tick - time.perf_counter()
                if pause > 0:
                    time.sleep(pause)
                else:
                    late += 1
    crossed = "passed" if q[4] > math.pi / 2 else "did not reach"
    print(
        f"q5 {crossed} pi/2 (final q5 = {q[4]:.4f}); lowest sigma_hat {lowest_sigma:.4f}, "
        f"highest lambda {highest_lambda:.4f}, lowest w {lowest_w:.4f}, fastest joint "
        f"{fastest:.3f} rad/s; {missed} periods without a step, {late} late"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
