"""A server that dies or stops under a connected client, and comes back.

iceoryx2 does not notice a server killed with SIGKILL: its writer stays registered on the
client's reply board until a dead-node cleanup removes it. Until then only the client's
timeout catches it, and the client must then resume by itself once a server serves the
instance again.
"""

from __future__ import annotations

import signal
import subprocess
import sys
import time

import pytest

import ikd

from conftest import TR400_DX, TR400_Q0, Server

TIMEOUT = 0.3
#: Slack on top of the timeout for a debug-build client on a loaded two-core machine.
SLACK = 1.0


def timed_step(client):
    start = time.monotonic()
    try:
        return client.step(TR400_Q0, TR400_DX), time.monotonic() - start
    except ikd.IkdError as error:
        return error, time.monotonic() - start


def test_killed_server_times_out_and_the_client_recovers(own_server):
    own_server.start()
    client = own_server.client(timeout=TIMEOUT)
    assert isinstance(client.step(TR400_Q0, TR400_DX), ikd.StepResult)

    own_server.stop(signal.SIGKILL)
    outcome, elapsed = timed_step(client)
    assert isinstance(outcome, ikd.IkdTimeoutError), outcome
    assert TIMEOUT <= elapsed < TIMEOUT + SLACK
    # The timeout dropped the connection and cleaned up the dead server: the next call
    # finds no server at once instead of waiting again.
    outcome, elapsed = timed_step(client)
    assert isinstance(outcome, ikd.NoServerError), outcome
    assert elapsed < SLACK

    own_server.start()
    result, _ = timed_step(client)
    assert isinstance(result, ikd.StepResult), result
    assert result.instance_seq == 0  # a fresh server, answered through the same client
    client.close()


def test_kill_and_restart_between_two_steps(own_server):
    """The client never saw the server die: at most one timeout, then it carries on."""
    own_server.start()
    client = own_server.client(timeout=TIMEOUT)
    client.step(TR400_Q0, TR400_DX)
    own_server.stop(signal.SIGKILL)
    own_server.start()
    outcomes = [timed_step(client)[0] for _ in range(3)]
    assert all(isinstance(o, (ikd.StepResult, ikd.IkdTimeoutError)) for o in outcomes), outcomes
    assert sum(isinstance(o, ikd.IkdTimeoutError) for o in outcomes) <= 1, outcomes
    assert isinstance(outcomes[-1], ikd.StepResult)
    client.close()


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_stopped_server_is_reported_at_once(own_server, sig):
    """A clean shutdown disconnects the service: no server, no need to wait for a timeout."""
    own_server.start()
    client = own_server.client(timeout=5.0)
    client.step(TR400_Q0, TR400_DX)
    own_server.stop(sig)
    outcome, elapsed = timed_step(client)
    assert isinstance(outcome, ikd.NoServerError), outcome
    assert elapsed < SLACK
    own_server.start()
    assert isinstance(timed_step(client)[0], ikd.StepResult)
    client.close()


def test_a_stopped_server_costs_each_call_its_timeout_only(own_server):
    """A stopped (SIGSTOP) server answers nothing, attach requests included: every call
    fails after its own timeout, whether it steps, sends an attach request or waits again
    for the one sent before (the same connection, until ``ATTACH_PATIENCE`` has passed);
    once the server continues, the client carries on."""
    own_server.start()
    client = own_server.client(timeout=TIMEOUT)
    client.step(TR400_Q0, TR400_DX)
    own_server.process.send_signal(signal.SIGSTOP)
    outcomes, tags = [], []
    try:
        while len(outcomes) < 2 or tags[-1] is not None:
            outcomes.append(timed_step(client))
            tags.append(client._connection.reply_tag if client._connection else None)
            assert len(outcomes) < 20, "the unanswered attach was never given up"
    finally:
        own_server.process.send_signal(signal.SIGCONT)
    for outcome, elapsed in outcomes:
        assert isinstance(outcome, ikd.IkdTimeoutError), outcome
        assert TIMEOUT <= elapsed < TIMEOUT + SLACK
    # The step's timeout dropped the connection; the next calls waited on one attach request
    # (one reply tag), and the last gave up on it.
    assert tags[0] is None and len(set(tags[1:-1])) == 1, tags
    assert all("attach" in str(outcome) for outcome, _ in outcomes[1:])
    patience = ikd.transport.ATTACH_PATIENCE
    assert patience <= sum(elapsed for _, elapsed in outcomes[1:]) < patience + TIMEOUT + SLACK
    result, _ = timed_step(client)
    assert isinstance(result, ikd.StepResult), result
    client.close()


def test_a_timeout_shorter_than_attaching_still_reconnects(own_server):
    """The server opens a client's boards before it answers an attach (milliseconds): a
    client whose timeout is shorter (a spinning one keeps to it to the µs) waits for the
    answer over several calls instead of sending a new request each time."""
    own_server.start()
    client = own_server.client(timeout=0.0005, wait="spin")  # creating it waits longer
    own_server.stop(signal.SIGTERM)
    own_server.start()
    failures, tags = [], set()
    deadline = time.monotonic() + 10 * ikd.transport.ATTACH_PATIENCE
    while True:
        outcome, elapsed = timed_step(client)
        tags.add(client._connection.reply_tag if client._connection else None)
        if isinstance(outcome, ikd.StepResult):
            break
        assert isinstance(outcome, ikd.IkdTimeoutError), outcome
        assert elapsed < SLACK
        failures.append(outcome)
        assert time.monotonic() < deadline, f"never reconnected: {failures[-3:]}"
    assert outcome.instance_seq == 0  # answered by the restarted server
    # A new attach request only after a step's own timeout dropped the connection (rare: a
    # round trip takes µs), never while one is awaited.
    step_timeouts = sum("attach" not in str(f) for f in failures)
    tags.discard(None)
    assert len(tags) <= 1 + step_timeouts, f"{len(tags)} attach requests: {failures}"
    client.close()


def test_discovery_forgets_a_killed_server(own_server):
    """Listing creates a node, and node creation cleans up dead nodes: a killed server drops
    out of discovery at once, while another live server keeps answering."""
    other = Server(own_server.namespace, {"other": "irb2000"})
    try:
        own_server.start()
        other.start()
        assert [d.name for d in ikd.list_instances(own_server.namespace.config)] == [
            "other",
            "tr400",
        ]
        own_server.stop(signal.SIGKILL)
        start = time.monotonic()
        listed = ikd.list_instances(own_server.namespace.config, timeout=TIMEOUT)
        assert [d.name for d in listed] == ["other"]
        assert time.monotonic() - start < TIMEOUT
        other.stop(signal.SIGKILL)
        with pytest.raises(ikd.NoServerError):
            ikd.list_instances(own_server.namespace.config, timeout=TIMEOUT)
    finally:
        other.stop()


CTRL_C_CHILD = """
import sys, time, ikd
client = ikd.Client("tr400", timeout=20.0, config=sys.argv[1], wait=sys.argv[2])
print("connected", flush=True)
sys.stdin.readline()  # the server is stopped now
start = time.monotonic()
try:
    client.step([0.0, -0.1, 0.1, -0.1, 1.17], [0.0] * 5)
except KeyboardInterrupt:
    print(f"interrupted after {time.monotonic() - start:.3f} s", flush=True)
"""


@pytest.mark.parametrize("wait", ["event", "hybrid", "spin"])
def test_ctrl_c_interrupts_a_waiting_step(own_server, wait):
    """A stopped (SIGSTOP) server never answers; Ctrl-C must not wait for the 20 s timeout."""
    own_server.start()
    child = subprocess.Popen(
        [sys.executable, "-c", CTRL_C_CHILD, own_server.namespace.config, wait],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert child.stdout.readline().strip() == "connected"
        own_server.process.send_signal(signal.SIGSTOP)
        child.stdin.write("go\n")
        child.stdin.flush()
        time.sleep(0.3)
        child.send_signal(signal.SIGINT)
        out, err = child.communicate(timeout=10)
        assert out.startswith("interrupted after"), err
        assert float(out.split()[2]) < 5.0
    finally:
        child.kill()
        child.wait(timeout=10)
        own_server.process.send_signal(signal.SIGCONT)
