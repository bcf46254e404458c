"""Pose solves (``Client.ik``) against real ``ikd serve`` processes: the answer reaches its
target within the joint limits (checked by ``ikd fk``, in-process), the same request gives the
same q bit for bit, bad requests raise their status's error, and a full queue raises
``BusyError``."""

from __future__ import annotations

import math
import threading

import pytest

import ikd

from conftest import Namespace, Server, fk_json

#: Joint positions of the IRB 2000 whose tip poses are the targets.
IRB_TARGETS = [
    [0.2, -0.3, 0.4, 0.5, 0.6, -0.7],
    [-1.0, 0.5, -0.8, 1.2, -0.9, 2.0],
    [2.5, 1.0, 0.3, -2.0, 1.5, 0.1],
]
#: A TR400 position its tip cannot reach (10 m out): a solve of it runs its whole budget.
UNREACHABLE = ([10.0, 0.0, 0.0], [[1, 0, 0], [0, 1, 0], [0, 0, 1]])


def rotation_angle(a, b) -> float:
    """The angle (rad) of the rotation between two rotation matrices (rows)."""
    trace = sum(a[k][i] * b[k][i] for i in range(3) for k in range(3))
    return math.acos(max(-1.0, min(1.0, (trace - 1.0) / 2.0)))


@pytest.mark.parametrize("q", IRB_TARGETS)
def test_a_pose_solve_reaches_its_target_within_the_limits(server, q):
    target = fk_json("irb2000", q)
    with server.client("irb") as arm:
        result = arm.ik(target["position"], target["rotation"], timeout_ms=2000)
        joints = arm.describe().joints
    assert result.converged and result.stop == "converged", result
    assert result.position_error <= 1e-5 and result.rotation_error <= 1e-5
    assert len(result.q) == 6
    for qj, limit in zip(result.q, joints):
        assert limit.lower <= qj <= limit.upper
    reached = fk_json("irb2000", result.q)
    distance = math.dist(reached["position"], target["position"])
    assert distance <= 1e-5 * (1 + 1e-9)
    assert rotation_angle(reached["rotation"], target["rotation"]) <= 2e-5
    assert result.iterations >= 1 and result.solve_ns > 0


def test_the_same_request_gives_the_same_answer(server):
    target = fk_json("tr400", [0.3, -0.2, 0.4, 0.6, 1.0])
    seed = [0.0, 0.0, 0.0, 0.0, 0.5]
    # Flat rotation and nested rows are the same request; so are two instances of a profile.
    flat = [x for row in target["rotation"] for x in row]
    with server.client("tr400") as a, server.client("left") as b:
        first = a.ik(target["position"], target["rotation"], seed, timeout_ms=2000)
        again = a.ik(target["position"], flat, seed, timeout_ms=2000)
        other = b.ik(target["position"], target["rotation"], seed, timeout_ms=2000)
    assert first.converged
    for r in (again, other):
        assert [x.hex() for x in map(float, r.q)] == [x.hex() for x in map(float, first.q)]
        assert (r.iterations, r.restarts) == (first.iterations, first.restarts)


@pytest.mark.parametrize(
    "args, kwargs, error, words",
    [
        (([math.nan, 0, 1], None), {}, ikd.NonFiniteError, "position"),
        (([0.5, 0, 1], None), {"rotation": [[2, 0, 0], [0, 1, 0], [0, 0, 1]]}, ikd.InvalidSettingError, "rotation"),
        (([0.5, 0, 1], [0.0, 0.0, 0.0]), {}, ikd.WrongJointCountError, "n_joints is 3"),
        (([0.5, 0, 1], [0.0, 2.0, 0.0, 0.0, 0.0]), {}, ikd.OutOfRangeError, "outside its range"),
        (([0.5, 0, 1], None), {"tolerance": 0.0}, ikd.InvalidSettingError, "tolerance"),
        (([0.5, 0, 1], None), {"timeout_ms": -1.0}, ikd.InvalidSettingError, "timeout_ms"),
        (([0.5, 0, 1], None), {"max_iterations": 0}, ikd.InvalidSettingError, "max_iterations"),
    ],
)
def test_bad_pose_requests_raise_their_status(server, args, kwargs, error, words):
    position, seed = args
    rotation = kwargs.pop("rotation", [[1, 0, 0], [0, 1, 0], [0, 0, 1]])
    with server.client("tr400") as arm:
        with pytest.raises(error) as refused:
            arm.ik(position, rotation, seed, **kwargs)
        assert words in refused.value.detail
        # The server goes on serving poses.
        assert arm.ik(*UNREACHABLE, timeout_ms=1.0).stop == "timed_out"


def test_what_the_wire_cannot_carry_is_refused_here(server):
    with server.client("tr400") as arm:
        with pytest.raises(ikd.InputError):
            arm.ik([0, 0], [[1, 0, 0], [0, 1, 0], [0, 0, 1]])
        with pytest.raises(ikd.InputError):
            arm.ik([0, 0, 1], [1, 0, 0, 0, 1, 0])
        with pytest.raises(ikd.InputError):
            arm.ik([0, 0, 1], [[1, 0, 0], [0, 1, 0], [0, 0, 1]], [0.0] * 17)
        with pytest.raises(ikd.InputError):
            arm.ik([0, 0, 1], [[1, 0, 0], [0, 1, 0], [0, 0, 1]], max_restarts=-1)


def test_a_full_pose_queue_raises_busy():
    ns = Namespace()
    srv = Server(ns, {"tr400": "tr400"}, ["--pose-workers", "1", "--pose-queue", "1"])
    try:
        srv.start()
        outcomes: list[str] = []
        lock = threading.Lock()

        def ask() -> None:
            with srv.client("tr400", timeout=10.0) as arm:
                try:
                    result = arm.ik(*UNREACHABLE, timeout_ms=400.0)
                    outcome = result.stop
                except ikd.BusyError as busy:
                    assert "1 pose requests are waiting" in busy.detail
                    outcome = "busy"
            with lock:
                outcomes.append(outcome)

        # One solving, one queued: of four clients asking at once, at least one is refused.
        threads = [threading.Thread(target=ask) for _ in range(4)]
        for t in threads:
            t.start()
        for t in threads:
            t.join(timeout=60)
        assert len(outcomes) == 4, outcomes
        assert "busy" in outcomes and "timed_out" in outcomes, outcomes
        assert set(outcomes) <= {"busy", "timed_out"}, outcomes
    finally:
        srv.stop()
        ns.remove()
