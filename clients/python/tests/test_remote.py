"""``RemoteClient`` against ``ikd serve --zenoh`` on loopback (127.0.0.1, peer mode, explicit
endpoints, no multicast scouting): two servers in namespaces and cells of their own, as two
machines would be, and remote clients that discover and step both, equal to the local
clients' answers; pose solves; refusals, as locally; bad payloads answered with an error
reply; a stopped or killed server reported within the client's timeout."""

from __future__ import annotations

import signal
import socket
import subprocess
import sys
import time
from pathlib import Path
from typing import Sequence

import pytest
import zenoh

import ikd
from ikd import remote, wire
from ikd.request import encode

from conftest import IKD, REPO, START_TIMEOUT, TR400_DX, TR400_Q0, Namespace, Server, fk_json

#: The remote clients' timeout.
TIMEOUT = 2.0
#: A shorter one for the addresses that are looked up in vain (each waits it in full).
MISSING_TIMEOUT = 0.3
IRB_Q = [0.2, -0.3, 0.4, 0.5, 0.6, -0.7]
IRB_DX = [0.001, -0.002, 0.0015, 0.002, -0.001, 0.003]
#: Both cells serve ``twin``: it can be named only with its cell.
CELL_A = ("cell-a", {"left": "tr400", "twin": "tr400"})
CELL_B = ("cell-b", {"right": "irb2000", "twin": "tr400"})


def _binary_serves_remotely() -> bool:
    done = subprocess.run(
        [str(IKD), "serve", "--help"], cwd=REPO, capture_output=True, text=True, timeout=60
    )
    return "--zenoh-cell" in done.stdout


if not _binary_serves_remotely():
    pytest.skip(
        f"{IKD} is built without Zenoh (cargo build -p ikd-cli --features zenoh)",
        allow_module_level=True,
    )


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def zenoh_config(listen: Sequence[int], connect: Sequence[int]) -> str:
    """A Zenoh peer configuration on loopback, listening on and connecting to these ports."""

    def endpoints(ports: Sequence[int]) -> str:
        return ", ".join(f'"tcp/127.0.0.1:{p}"' for p in ports)

    return (
        f'{{ mode: "peer", listen: {{ endpoints: [{endpoints(listen)}] }}, '
        f"connect: {{ endpoints: [{endpoints(connect)}] }}, "
        "scouting: { multicast: { enabled: false } } }"
    )


class Cell:
    """One served cell: ``ikd serve --zenoh`` in an iceoryx2 namespace of its own, listening
    for Zenoh peers on a port of its own."""

    def __init__(self, name: str, instances: dict[str, str]) -> None:
        self.name = name
        self.namespace = Namespace()
        self.port = free_port()
        config = self.namespace.dir / "zenoh.json5"
        config.write_text(zenoh_config([self.port], []))
        options = ["--zenoh", "--zenoh-config", str(config), "--zenoh-cell", name]
        self.server = Server(self.namespace, instances, options)

    def start(self) -> Cell:
        self.server.start()
        deadline = time.monotonic() + START_TIMEOUT
        while "serving remotely" not in self.server.log.read_text(errors="replace"):
            if time.monotonic() > deadline or self.server.process.poll() is not None:
                pytest.fail(f"the bridge of {self.name} did not start: {self.server.log_text()}")
            time.sleep(0.02)
        return self

    def stop(self) -> None:
        self.server.stop()
        self.namespace.remove()


def client_config(directory: Path, cells: Sequence[Cell]) -> str:
    """The path of a client configuration connecting to every cell."""
    path = directory / "client-zenoh.json5"
    path.write_text(zenoh_config([], [c.port for c in cells]))
    return str(path)


@pytest.fixture(scope="module")
def cells():
    started: list[Cell] = []
    try:
        for name, instances in (CELL_A, CELL_B):
            started.append(Cell(name, instances).start())
        yield started
    finally:
        for cell in started:
            cell.stop()


@pytest.fixture(scope="module")
def config(cells, tmp_path_factory) -> str:
    return client_config(tmp_path_factory.mktemp("remote"), cells)


def close(a, b, tol: float = 1e-12) -> bool:
    return all(abs(x - y) <= tol * (1.0 + abs(y)) for x, y in zip(a, b))


def test_discovery_lists_the_instances_of_both_cells(cells, config):
    found = ikd.list_remote_instances(config, timeout=TIMEOUT)
    listed = [(r.address, r.description.profile, r.description.n_joints) for r in found]
    assert listed == [
        ("cell-a/left", "tr400", 5),
        ("cell-a/twin", "tr400", 5),
        ("cell-b/right", "irb2000", 6),
        ("cell-b/twin", "tr400", 5),
    ]
    assert [r.description.server_pid for r in found] == [
        cell.server.process.pid for cell in cells for _ in range(2)
    ]


def test_the_zenoh_config_env_variable_is_the_default(config, monkeypatch):
    monkeypatch.setenv(remote.ZENOH_CONFIG_ENV, config)
    assert [r.address for r in ikd.list_remote_instances(timeout=TIMEOUT)][0] == "cell-a/left"


@pytest.mark.parametrize(
    "cell, address, q, dx",
    [(0, "left", TR400_Q0, TR400_DX), (1, "cell-b/right", IRB_Q, IRB_DX)],
)
def test_remote_steps_equal_the_local_clients(cells, config, cell, address, q, dx):
    name = address.rsplit("/", 1)[-1]
    far = ikd.RemoteClient(address, TIMEOUT, config=config)
    with far, cells[cell].server.client(name) as near:
        assert far.instance == f"{cells[cell].name}/{name}"
        assert far.describe() == near.describe()
        for _ in range(3):
            remote_dq, local_dq = far.step(q, dx).dq, near.step(q, dx).dq
            # Each step warm-starts from the instance's previous one: equal to rounding.
            assert close(remote_dq, local_dq), (list(remote_dq), list(local_dq))
            assert any(v != 0.0 for v in remote_dq)
        # Overrides travel in the request as they do locally.
        assert close(far.step(q, dx, mode="pinv").dq, near.step(q, dx, mode="pinv").dq)


def test_a_refusal_raises_the_local_clients_exception(cells, config):
    far = ikd.RemoteClient("cell-a/left", TIMEOUT, config=config)
    with far, cells[0].server.client("left") as near:
        raised = []
        for client in (far, near):
            with pytest.raises(ikd.RefusedError) as refused:
                client.step(TR400_Q0[1:], TR400_DX)
            raised.append((type(refused.value), refused.value.detail))
        assert raised[0] == raised[1]
        assert raised[0][0] is ikd.WrongJointCountError
        # A task label is looked up in the remote description.
        weighted = {"weighted": ["ang z tool"], "w_min": 0.5}
        assert close(
            far.step(TR400_Q0, TR400_DX, **weighted).weights,
            near.step(TR400_Q0, TR400_DX, **weighted).weights,
        )


def test_call_returns_any_status_and_echoes_the_seq(config):
    with ikd.RemoteClient("cell-a/left", TIMEOUT, config=config) as far:
        request = encode(TR400_Q0, TR400_DX, list)
        request.version = 99
        response = far.call(request)
        assert response.status == ikd.BadVersionError.status
        assert response.seq == request.seq == 1
        assert "99" in wire.text(response.detail)


def test_a_remote_pose_solve_converges(config):
    target = fk_json("irb2000", IRB_Q)
    with ikd.RemoteClient("right", TIMEOUT, config=config) as far:
        # A debug build on a loaded machine: time enough for the restarts this target may need.
        result = far.ik(target["position"], target["rotation"], timeout_ms=1000.0)
        assert result.converged, result
        assert result.position_error <= 1e-5 and result.rotation_error <= 1e-5
        # A refused seed, as locally.
        with pytest.raises(ikd.WrongJointCountError):
            far.ik(target["position"], target["rotation"], [0.0] * 3)


def test_addresses_name_one_cell(config):
    for missing in ("nosuch", "cell-b/left", "cell-c/left"):
        with pytest.raises(ikd.NoServerError):
            ikd.RemoteClient(missing, MISSING_TIMEOUT, config=config)
    with pytest.raises(ikd.InputError, match="cell-a, cell-b"):
        ikd.RemoteClient("twin", TIMEOUT, config=config)
    for bad in ("bad/name/x", "*/left", "cell-a/"):
        with pytest.raises(ikd.InputError):
            ikd.RemoteClient(bad, TIMEOUT, config=config)


def test_bad_payloads_get_an_error_reply(config):
    # The client's own session (its config given as a zenoh.Config), whose routes to the
    # bridge are known once the client exists, sends what no ikd client would.
    with ikd.RemoteClient("cell-a/left", TIMEOUT, config=zenoh.Config.from_file(config)) as far:
        session = far._session
        request = encode(TR400_Q0, TR400_DX, list)
        payload = bytes(request)

        def ask(key: str, data: bytes) -> str:
            start = time.perf_counter()
            replies = session.get(key, payload=data, timeout=TIMEOUT)
            with pytest.raises(ikd.IpcError) as error:
                remote._first_answer(replies, key, start, TIMEOUT)
            return str(error.value)

        for short in (b"", payload[:10], payload[:-1], payload + b"\0"):
            assert "bytes" in ask("ikd/cell-a/left/step", short)
        assert "PoseRequest" in ask("ikd/cell-a/left/ik", payload[:17])
        assert "no instance" in ask("ikd/cell-a/nosuch/step", payload)
        # And the instance still serves.
        assert far.step(TR400_Q0, TR400_DX).dq is not None


def test_a_stopped_or_killed_server_is_reported_within_the_timeout(cells, tmp_path):
    doomed = Cell("cell-k", {"arm": "tr400"}).start()
    try:
        config = client_config(tmp_path, [doomed, cells[1]])
        arm = ikd.RemoteClient("cell-k/arm", TIMEOUT, config=config)
        right = ikd.RemoteClient("cell-b/right", TIMEOUT, config=config)
        with arm, right:
            arm.step(TR400_Q0, TR400_DX)
            # Stopped, it keeps its Zenoh links but answers nothing: the query times out.
            doomed.server.process.send_signal(signal.SIGSTOP)
            start = time.perf_counter()
            with pytest.raises(ikd.IkdTimeoutError):
                arm.step(TR400_Q0, TR400_DX)
            assert TIMEOUT <= time.perf_counter() - start <= TIMEOUT + 0.5
            doomed.server.process.send_signal(signal.SIGCONT)
            arm.step(TR400_Q0, TR400_DX)
            doomed.server.stop()  # SIGKILL
            start = time.perf_counter()
            with pytest.raises((ikd.IkdTimeoutError, ikd.NoServerError)):
                arm.step(TR400_Q0, TR400_DX)
            assert time.perf_counter() - start <= TIMEOUT + 0.5
            # The other cell serves on.
            right.step(IRB_Q, IRB_DX)
    finally:
        doomed.stop()


def test_without_zenoh_the_package_works_and_remote_says_what_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "zenoh", None)  # what a missing package looks like
    with pytest.raises(ImportError, match=r"pip install 'ikd-client\[remote\]'"):
        ikd.RemoteClient("cell-a/left")
    with pytest.raises(ImportError, match="eclipse-zenoh"):
        ikd.list_remote_instances()
