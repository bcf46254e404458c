"""Steps over shared memory against ``ikd solve --json`` (the same step in-process), every
served instance, every override the CLI can express, and discovery."""

from __future__ import annotations

import math

import pytest

import ikd
from ikd import result as result_module
from ikd import wire

from conftest import INSTANCES, TR400_DX, TR400_Q0, as_list, solve_json

TOL = 1e-12
#: Near the TR400's wrist singularity (cos q5 = 0.05 < ε = 0.2): the region law is active.
TR400_Q_NEAR = [0.1, -0.2, 0.3, -0.2, math.pi / 2 - 0.05]
IRB_Q = [0.2, -0.3, 0.4, 0.5, 0.6, -0.7]
IRB_DX = [0.001, -0.002, 0.0015, 0.002, -0.001, 0.003]
PANDA_Q = [0.1, -0.3, 0.2, -2.2, 0.1, 2.0, 0.8]
PANDA_POSTURE = [0.0, 0.0, 0.0, -1.5, 0.0, 1.5, 0.0]

# (instance, q, dx, step() keyword overrides, the same as `ikd solve` flags)
CASES = [
    ("tr400", TR400_Q0, TR400_DX, {}, []),
    ("tr400", TR400_Q_NEAR, TR400_DX, {}, []),
    ("left", TR400_Q_NEAR, TR400_DX, {}, []),
    ("tr400", TR400_Q_NEAR, TR400_DX, {"mode": "pinv"}, ["--mode", "pinv"]),
    ("tr400", TR400_Q_NEAR, TR400_DX, {"mode": "dls"}, ["--mode", "dls"]),
    ("tr400", TR400_Q_NEAR, TR400_DX, {"lambda_": 0.05}, ["--lambda", "0.05"]),
    (
        "tr400",
        TR400_Q_NEAR,
        TR400_DX,
        {"epsilon": 0.3, "lambda_max": 0.2, "w_min": 0.1},
        ["--epsilon", "0.3", "--lambda-max", "0.2", "--w-min", "0.1"],
    ),
    (
        "tr400",
        TR400_Q_NEAR,
        TR400_DX,
        {"weights": [1.0, 0.5, 1.0, 2.0, 1.0]},
        ["--weights", "1,0.5,1,2,1"],
    ),
    # A large increment with a short period: the joint speed limits scale δq down.
    ("tr400", TR400_Q0, [0.05, 0.0, 0.0, 0.3, 0.2], {"dt": 0.005}, ["--dt", "0.005"]),
    ("irb", IRB_Q, IRB_DX, {}, []),
    ("irb", IRB_Q, IRB_DX, {"mode": "wdls", "w_min": 0.2}, ["--mode", "wdls", "--w-min", "0.2"]),
    # The redundant arm: joint weights and both null-space objectives.
    ("panda", PANDA_Q, IRB_DX, {}, []),
    (
        "panda",
        PANDA_Q,
        IRB_DX,
        {"joint_weights": [1, 1, 1, 1, 0.5, 0.5, 0.5], "limit_avoidance": 2.0},
        ["--joint-weights", "1,1,1,1,0.5,0.5,0.5", "--limit-avoidance", "2"],
    ),
    (
        "panda",
        PANDA_Q,
        IRB_DX,
        {"posture": PANDA_POSTURE, "posture_gain": 3.0},
        ["--posture", ",".join(map(str, PANDA_POSTURE)), "--posture-gain", "3"],
    ),
]

VECTORS = [
    "dq",
    "singular_values",
    "weights",
    "achieved_dx",
    "task_error",
    "degenerate_direction",
    "dq_task",
    "dq_null",
    "joint_weights",
]


def assert_close(ours, reference, what):
    assert len(ours) == len(reference), what
    for i, (a, b) in enumerate(zip(ours, reference)):
        assert abs(a - b) <= TOL, f"{what}[{i}]: {a!r} vs {b!r}"


def assert_matches_solve(result: ikd.StepResult, reference: dict):
    for name in VECTORS:
        assert_close(as_list(getattr(result, name)), reference[name], name)
    for ours, key in [
        (result.lambda_, "lambda"),
        (result.sigma_hat, "sigma_hat"),
        (result.velocity_scale, "velocity_scale"),
    ]:
        assert abs(ours - reference[key]) <= TOL, key
    if reference["condition_number"] is None:  # JSON has no infinity
        assert result.condition_number == math.inf
    else:
        assert math.isclose(result.condition_number, reference["condition_number"], rel_tol=TOL)
    assert result.in_singular_region == reference["in_singular_region"]
    assert result.scaled == reference["scaled"]
    assert result.clipped == reference["clipped"]
    assert result.clipped_joints == reference["clipped_joints"]


@pytest.mark.parametrize("instance, q, dx, overrides, flags", CASES)
def test_step_equals_ikd_solve(server, instance, q, dx, overrides, flags):
    with server.client(instance) as client:
        result = client.step(q, dx, **overrides)
    assert_matches_solve(result, solve_json(INSTANCES[instance], q, dx, *flags))


def test_the_cases_cover_the_interesting_paths(server):
    """Guards the table above: the region, speed scaling and both robots are exercised."""
    with server.client() as client:
        assert not client.step(TR400_Q0, TR400_DX).in_singular_region
        assert client.step(TR400_Q_NEAR, TR400_DX).in_singular_region
        assert client.step(TR400_Q0, [0.05, 0.0, 0.0, 0.3, 0.2], dt=0.005).scaled
    with server.client("panda") as client:
        assert max(abs(x) for x in client.step(PANDA_Q, IRB_DX, limit_avoidance=2.0).dq_null) > 0


def test_weighted_rows_follow_the_region_law(server):
    """``weighted`` (not expressible with ``ikd solve``): the paper's W1, w on y0 only."""
    w_min, epsilon = 0.1, 0.2
    with server.client() as client:
        for rows in ([1], ["lin y base"]):
            result = client.step(TR400_Q_NEAR, TR400_DX, weighted=rows, w_min=w_min)
            ratio = result.sigma_hat / epsilon
            w = 1 - (1 - w_min) * math.sqrt(1 - ratio**2)
            assert_close(as_list(result.weights), [1.0, w, 1.0, 1.0, 1.0], "weights")
        # The profile's own weighted row is "ang y tool" (row 3): the same as the default.
        default = client.step(TR400_Q_NEAR, TR400_DX)
        explicit = client.step(TR400_Q_NEAR, TR400_DX, weighted=["ang y tool"])
        assert_close(as_list(explicit.dq), as_list(default.dq), "dq")


def test_results_carry_the_bookkeeping(server):
    with server.client("left") as client:
        first = client.step(TR400_Q0, TR400_DX)
        second = client.step(TR400_Q0, TR400_DX)
    assert second.seq == first.seq + 1
    assert second.instance_seq > first.instance_seq
    assert first.solve_ns > 0


def test_numpy_is_optional(server, monkeypatch):
    with server.client() as client:
        with_numpy = client.step(TR400_Q0, TR400_DX)
        monkeypatch.setattr(result_module, "_np", None)
        without = client.step(TR400_Q0, TR400_DX)
    assert type(with_numpy.dq).__module__ == "numpy"
    assert isinstance(without.dq, list) and isinstance(without.singular_values, list)
    assert_close(without.dq, as_list(with_numpy.dq), "dq")


def test_inputs_may_be_lists_tuples_or_arrays(server):
    np = pytest.importorskip("numpy")
    with server.client() as client:
        results = [
            client.step(TR400_Q0, TR400_DX),
            client.step(tuple(TR400_Q0), tuple(TR400_DX)),
            client.step(np.array(TR400_Q0), np.array(TR400_DX)),
        ]
    for r in results[1:]:
        assert_close(as_list(r.dq), as_list(results[0].dq), "dq")


@pytest.mark.parametrize("wait", ["spin", "event", "hybrid"])
def test_every_wait_strategy_works(server, wait):
    with server.client(wait=wait) as client:
        for _ in range(50):
            client.step(TR400_Q0, TR400_DX)


def test_describe_and_list_instances(server):
    with server.client() as client:
        described = client.describe()
    assert described.name == "tr400" and described.profile == "tr400"
    assert described.task == ["lin x base", "lin y base", "lin z base", "ang y tool", "ang z tool"]
    assert described.n_joints == 5 and described.n_rows == 5
    assert described.rate_hz == 100.0
    assert described.joints[1] == ikd.JointRange(-1.2, 1.2, 1.0)
    assert described.joint_names == [f"joint_{j}" for j in range(1, 6)]
    assert described.server_pid == server.process.pid

    listed = ikd.list_instances(server.namespace.config, timeout=2.0)
    assert [d.name for d in listed] == sorted(INSTANCES)
    assert {d.name: d.profile for d in listed} == INSTANCES
    irb = next(d for d in listed if d.name == "irb")
    assert irb.n_joints == 6 and irb.task[3:] == ["ang x base", "ang y base", "ang z base"]


def test_config_from_the_environment(server, monkeypatch):
    monkeypatch.setenv("IKD_ICEORYX_CONFIG", server.namespace.config)
    with ikd.Client("tr400", timeout=2.0) as client:
        client.step(TR400_Q0, TR400_DX)
    assert "tr400" in {d.name for d in ikd.list_instances(timeout=2.0)}


def test_raw_call_returns_the_wire_response(server):
    """``Client.call`` is the zero-decoding path: the struct as the server wrote it."""
    request = wire.StepRequest(version=wire.PROTOCOL_VERSION, n_joints=5, n_rows=5)
    request.q[:5] = TR400_Q0
    request.dx[:5] = TR400_DX
    with server.client() as client:
        response = client.call(request)
        assert response.status == wire.STATUS_OK
        assert response.seq == request.seq and (response.n_joints, response.n_rows) == (5, 5)
        assert wire.text(response.detail) == ""
