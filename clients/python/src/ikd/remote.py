"""``RemoteClient``: steps and pose solves on an instance that ``ikd serve --zenoh`` serves on
any machine the Zenoh network reaches, and ``list_remote_instances``.

Requests and answers are the wire structs as their bytes, on the keys of
``wire.RemoteKeys``; every served instance announces itself with a liveliness token
``ikd/<cell>/<instance>``. The server's bridge relays each query to its local server as a
local client, so a remote step is the same computation, warm start included, as a local one.

Zenoh (PyPI ``eclipse-zenoh``, the ``remote`` extra) is imported on first use only, so the
local client works without it.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable, TypeVar, Union

from . import wire
from .base import BaseClient, check_answer
from .errors import IkdError, IkdTimeoutError, InputError, IpcError, NoServerError, ProtocolError
from .result import InstanceDescription

if TYPE_CHECKING:
    import zenoh

#: The environment variable naming a Zenoh configuration file when none is given.
ZENOH_CONFIG_ENV = "ZENOH_CONFIG"

#: A Zenoh configuration: the path of a file (JSON5 or YAML), or a ``zenoh.Config``.
ConfigArg = Union[str, "os.PathLike[str]", "zenoh.Config", None]

#: The longest single liveliness query of discovery: an empty answer is asked again after
#: it, since the tokens of a peer that has just connected arrive a little later.
_LIVELINESS_QUERY = 0.1
_LIVELINESS_RETRY = 0.01

T = TypeVar("T")
S = TypeVar("S", bound=ctypes.Structure)


def _zenoh():
    """The ``zenoh`` module, or an ``ImportError`` that says how to install it."""
    try:
        import zenoh  # noqa: PLC0415 (optional: only the remote transport needs it)
    except ImportError as e:
        raise ImportError(
            "the remote ikd client needs the eclipse-zenoh package: "
            "pip install 'ikd-client[remote]'"
        ) from e
    return zenoh


def _zenoh_call(what: str, operation: Callable[..., T], *args, **kwargs) -> T:
    """Runs a Zenoh operation; its failure (``zenoh.ZError``) is an ``IpcError``."""
    try:
        return operation(*args, **kwargs)
    except _zenoh().ZError as e:
        raise IpcError(f"Zenoh: {what}: {e}") from e


def _load_config(config: ConfigArg) -> zenoh.Config:
    """``config`` itself, else the file it names, else the file ``$ZENOH_CONFIG`` names,
    else Zenoh's default (peer mode, multicast scouting)."""
    zenoh = _zenoh()
    if isinstance(config, zenoh.Config):
        return config
    path = config if config is not None else os.environ.get(ZENOH_CONFIG_ENV)
    if path is None:
        return zenoh.Config()
    return _zenoh_call(f"the configuration {path}", zenoh.Config.from_file, os.fspath(path))


def _open_session(config: ConfigArg) -> zenoh.Session:
    return _zenoh_call("opening the session", _zenoh().open, _load_config(config))


def _one_answer_options() -> dict:
    """Query options for a key one queryable answers: the nearest serves it, and its answer
    is handed over as it arrives (no consolidation, which would hold it to the query's end)."""
    zenoh = _zenoh()
    return {
        "target": zenoh.QueryTarget.BEST_MATCHING,
        "consolidation": zenoh.ConsolidationMode.NONE,
    }


def _live_instances(
    session: zenoh.Session, selector: str, deadline: float
) -> list[tuple[str, str]]:
    """The ``(cell, instance)`` pairs whose liveliness tokens match ``selector``, sorted. An
    empty answer is asked again until ``deadline`` (a ``time.perf_counter`` value)."""
    liveliness = session.liveliness()
    while True:
        left = deadline - time.perf_counter()
        replies = _zenoh_call(
            "querying liveliness",
            liveliness.get,
            selector,
            timeout=min(max(left, 0.001), _LIVELINESS_QUERY),
        )
        found = set()
        for reply in replies:
            sample = reply.ok
            pair = None if sample is None else wire.parse_liveliness_key(str(sample.key_expr))
            if pair is not None:
                found.add(pair)
        if found or time.perf_counter() >= deadline:
            return sorted(found)
        time.sleep(_LIVELINESS_RETRY)


def _first_answer(replies, key: str, start: float, wait: float) -> bytes:
    """The payload of the first answer to a query sent at ``start`` that may take ``wait`` s.

    No answer in time is an ``IkdTimeoutError`` (the server died or is overloaded); the query
    ending earlier without one a ``NoServerError`` (nothing serves the key any more); an error
    reply from the bridge an ``IpcError`` with its text.
    """

    def timed_out() -> IkdTimeoutError:
        return IkdTimeoutError(
            f"no answer from '{key}' within {wait:.3f} s: the remote server is dead, stopped "
            "or overloaded, or the network is cut"
        )

    try:
        reply = replies.recv()
    except _zenoh().ZError:  # the query is over, and nothing answered
        if time.perf_counter() - start >= wait:
            raise timed_out() from None
        raise NoServerError(f"no remote server answers '{key}'") from None
    sample = reply.ok
    if sample is not None:
        return sample.payload.to_bytes()
    # Zenoh ends a timed-out query with an error reply of its own ("Timeout"), which names
    # the peer the query went to as its replier: only its time tells it from the bridge's.
    if time.perf_counter() - start >= wait:
        raise timed_out()
    why = reply.err.payload.to_bytes().decode("utf-8", errors="replace")
    raise IpcError(f"'{key}' answered an error: {why}")


def _decode(struct: type[S], key: str, data: bytes) -> S:
    """A wire struct read from an answer's bytes, which must be exactly its size."""
    size = ctypes.sizeof(struct)
    if len(data) != size:
        raise ProtocolError(
            f"'{key}' answered {len(data)} bytes, not the {size} of a {struct.__name__} of "
            f"protocol version {wire.PROTOCOL_VERSION}"
        )
    return struct.from_buffer_copy(data)


def _describe(session: zenoh.Session, keys: wire.RemoteKeys, timeout: float) -> InstanceDescription:
    """The description ``keys``' server gives of its instance."""
    start = time.perf_counter()
    replies = _zenoh_call(
        "querying the description",
        session.get,
        keys.describe,
        timeout=timeout,
        **_one_answer_options(),
    )
    data = _first_answer(replies, keys.describe, start, timeout)
    answer = _decode(wire.RemoteDescription, keys.describe, data)
    if answer.version != wire.PROTOCOL_VERSION:
        raise ProtocolError(
            f"this client speaks protocol version {wire.PROTOCOL_VERSION}, the remote server "
            f"{answer.version}"
        )
    return InstanceDescription.from_wire(answer.info, answer.server_pid)


@dataclass(frozen=True)
class RemoteInstance:
    """One instance served over Zenoh, and the cell (machine or robot cell) serving it."""

    cell: str
    description: InstanceDescription

    @property
    def address(self) -> str:
        """``CELL/INSTANCE``, the address ``RemoteClient`` takes."""
        return f"{self.cell}/{self.description.name}"


def list_remote_instances(config: ConfigArg = None, timeout: float = 2.0) -> list[RemoteInstance]:
    """Every instance served over the Zenoh network within ``timeout`` (s), sorted by cell and
    name. ``config`` is the Zenoh configuration (see ``RemoteClient``).

    An instance whose server vanishes between its token and its description is left out.
    Opens a Zenoh session of its own for the call.
    """
    session = _open_session(config)
    try:
        deadline = time.perf_counter() + timeout
        found = []
        for cell, name in _live_instances(session, wire.REMOTE_DISCOVERY_SELECTOR, deadline):
            left = max(deadline - time.perf_counter(), 0.001)
            with contextlib.suppress(IkdError):
                description = _describe(session, wire.RemoteKeys.of(cell, name), left)
                found.append(RemoteInstance(cell, description))
        return found
    finally:
        session.close()


def _resolve(session: zenoh.Session, address: str, timeout: float) -> tuple[str, str]:
    """``(cell, instance)`` of ``CELL/INSTANCE``, or of ``INSTANCE`` on the one cell serving
    it, as the liveliness tokens tell within ``timeout``."""
    cell, has_cell, name = address.partition("/")
    keys = wire.RemoteKeys.of(cell, name) if has_cell else wire.RemoteKeys.any_cell(address)
    live = _live_instances(session, keys.liveliness, time.perf_counter() + timeout)
    if not live:
        raise NoServerError(
            f"no cell serves '{address}': no liveliness token of it within {timeout} s"
        )
    if len(live) > 1:
        cells = ", ".join(c for c, _ in live)
        raise InputError(f"'{address}' is served by the cells {cells}: name one as CELL/{address}")
    return live[0]


class RemoteClient(BaseClient):
    """A client of one instance served over Zenoh (``ikd serve --zenoh``), with the calls of
    the local ``Client``: ``step``, ``call``, ``ik``, ``describe``.

    ``instance`` is ``CELL/INSTANCE``, or ``INSTANCE`` alone when exactly one cell serves it
    (``InputError`` naming the cells otherwise); ``.instance`` is then the full address.
    Creating the client waits up to ``timeout`` for the instance's liveliness token
    (``NoServerError`` without one). ``timeout`` (s) bounds each wait for an answer; a pose
    solve waits its ``timeout_ms`` budget beyond it. ``config`` is the Zenoh configuration:
    a file's path or a ``zenoh.Config`` (default: the file ``$ZENOH_CONFIG`` names, else
    Zenoh's default: peer mode, multicast scouting).

    The keys are the cell's, not a connection's: a restarted server of the cell is reached by
    the next call. A call with no answer in time raises ``IkdTimeoutError``, one whose query
    ends unanswered (no server serves the key) ``NoServerError``, an error reply of the
    server's bridge (a payload it cannot read, or its local server failing) ``IpcError``.

    Not thread-safe: use one client per thread.
    """

    def __init__(self, instance: str, timeout: float = 2.0, *, config: ConfigArg = None) -> None:
        super().__init__(instance, timeout)
        self._session: zenoh.Session | None = _open_session(config)
        self._seq = self._pose_seq = 0
        try:
            cell, name = _resolve(self._session, instance, timeout)
            self.instance = f"{cell}/{name}"
            self._keys = wire.RemoteKeys.of(cell, name)
            # Declared once: the route to the step queryable is resolved once, not per step.
            self._step = _zenoh_call(
                "declaring the step querier",
                self._session.declare_querier,
                self._keys.step,
                timeout=timeout,
                **_one_answer_options(),
            )
        except BaseException:
            self.close()
            raise

    def _live_session(self) -> zenoh.Session:
        if self._session is None:
            raise InputError(f"the remote client of '{self.instance}' is closed")
        return self._session

    def close(self) -> None:
        """Closes the Zenoh session (undeclaring the querier); the client is unusable
        afterwards."""
        session, self._session = self._session, None
        if session is not None:
            session.close()

    def call(self, request: wire.StepRequest) -> wire.StepResponse:
        """Sends a wire request as given (only ``seq``, ``wake`` and ``reply_tag`` are set
        here) and returns the server's response whatever its status, a struct of its own."""
        self._live_session()
        self._seq += 1
        request.seq = self._seq
        request.reply_tag = 0
        request.wake = wire.WAKE_NONE
        key = self._keys.step
        start = time.perf_counter()
        replies = _zenoh_call("sending the step query", self._step.get, payload=bytes(request))
        data = _first_answer(replies, key, start, self.timeout)
        response = _decode(wire.StepResponse, key, data)
        check_answer("step", request.seq, response.version, response.seq)
        return response

    def _call_pose(self, request: wire.PoseRequest) -> wire.PoseResponse:
        session = self._live_session()
        self._pose_seq += 1
        request.seq = self._pose_seq
        request.reply_tag = 0
        request.wake = wire.WAKE_NONE
        key, wait = self._keys.pose, self.pose_wait(request)
        start = time.perf_counter()
        # A query of its own rather than a querier's, whose timeout is fixed when declared:
        # each solve waits its own budget.
        replies = _zenoh_call(
            "sending the pose query",
            session.get,
            key,
            payload=bytes(request),
            timeout=wait,
            **_one_answer_options(),
        )
        response = _decode(wire.PoseResponse, key, _first_answer(replies, key, start, wait))
        check_answer("pose request", request.seq, response.version, response.seq)
        return response

    def describe(self, timeout: float | None = None) -> InstanceDescription:
        """The description the instance's server gives (task labels, joint ranges, rate);
        ``timeout`` defaults to the client's. One round trip."""
        return _describe(
            self._live_session(), self._keys, self.timeout if timeout is None else timeout
        )
