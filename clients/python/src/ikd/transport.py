"""The iceoryx2 side of a client: the namespace, the node, open endpoints and connections.

An ikd endpoint is three iceoryx2 services (see ``docs/protocol.md``): a request-response
service (an instance's attach service, or discovery), the *request-ready* event (one service
shared by every endpoint, notified with the endpoint's request id as the event id) the client
notifies so a sleeping server wakes up, and a *response-ready* event the server notifies so a
sleeping client wakes up. Neither a client port nor a blackboard can be waited on directly,
hence the events.

Steps (since protocol version 2) do not travel over request-response: a ``StepConnection`` creates
two blackboards of its own, named by a fresh reply tag, attaches them once through the
instance's attach service, then writes each request on its request board and polls its reply
board for the answer.

Everything here releases shared memory explicitly (``.delete()``) instead of leaving it to
the garbage collector: the server's limits are small (one request in flight per attach or
discovery client, 16 client ports, 16 attached clients), and exceeding one is an error.
"""

from __future__ import annotations

import contextlib
import ctypes
import itertools
import math
import os
import time
from typing import Callable, TypeVar

import iceoryx2 as iox

from . import wire
from .errors import (
    IkdError,
    InputError,
    IpcError,
    NoServerError,
    ProtocolError,
    UnusableError,
    refusal,
)

#: Environment variable naming the iceoryx2 config file, the same one ``ikd serve`` reads.
CONFIG_ENV = "IKD_ICEORYX_CONFIG"

#: How long to poll before sleeping on the response-ready event under ``wait="hybrid"``. A
#: TR400 round trip from Python took about 19 µs on a 2-vCPU AMD EPYC VM, 2026-12-16 (most of
#: it the wheel's Python code: 3-4 µs each to write the request board, notify and read the
#: reply board); catching it by polling saves a wake-up (15-60 µs, more on a VM), while a slow or
#: dead server costs no CPU after this.
DEFAULT_SPIN = 50e-6

#: How long a connection's attach request may stay unanswered (s) before the client gives up
#: on it (closes the connection, cleans up dead nodes, and attaches afresh on the next call).
#: The server opens the client's boards before it answers, which took 3-25 ms on a 2-vCPU AMD
#: EPYC VM (2026-12-16): more than a short step timeout (one 100 Hz period), so a call that
#: finds the answer not yet there raises ``IkdTimeoutError`` but keeps the request for the
#: next call to wait on. Creating a client waits this long (or its timeout, if longer) for the
#: answer.
ATTACH_PATIENCE = 1.0

WAIT_STRATEGIES = ("spin", "event", "hybrid")

_OPEN_MEANS_NO_SERVER = {"DoesNotExist", "IsMarkedForDestruction", "HangsInCreation"}
_reply_counter = itertools.count(1)
#: Gives the CPU away between polls: on a machine with few cores the scheduler tends to run a
#: woken client on the server's CPU, and a client spinning without yielding keeps the server
#: from answering until its spin ends (``docs/protocol.md``, waiting strategies).
_yield_cpu = getattr(os, "sched_yield", lambda: None)
#: Key type (``u64``, the wheel's type name of ``ctypes.c_uint64``) and the key of the one
#: entry of a client's boards.
_BoardKey = ctypes.c_uint64
_BOARD_KEY = _BoardKey(wire.BOARD_KEY)

T = TypeVar("T")


def new_reply_tag() -> int:
    """A reply tag unique among live processes: the pid and a per-process counter (never 0:
    the counter starts at 1). Every connection and every discovery takes a fresh one."""
    return (os.getpid() << 32) | (next(_reply_counter) & 0xFFFF_FFFF)


def check_wait(wait: str, timeout: float) -> None:
    """Refuses a wait strategy or timeout no wait could honour."""
    if wait not in WAIT_STRATEGIES:
        raise InputError(f"wait {wait!r} is not one of {', '.join(WAIT_STRATEGIES)}")
    if not 0 < timeout < math.inf:
        raise InputError(f"timeout must be a finite number of seconds > 0, got {timeout!r}")


def load_config(path: str | None) -> iox.config.Config | None:
    """The iceoryx2 config from ``path``, else from ``$IKD_ICEORYX_CONFIG``, else ``None``.

    ``None`` leaves iceoryx2 to its own lookup (``config/iceoryx2.toml``, then the user and
    system folders). The config's root path and prefix select the namespace: they must be the
    server's, or the client simply finds no server.
    """
    path = path if path is not None else os.environ.get(CONFIG_ENV)
    if path is None:
        return None
    if not os.path.isfile(path):
        raise IpcError(f"iceoryx2 config {path}: no such file")
    try:
        return iox.config.from_file(iox.FilePath.new(os.path.abspath(path)))
    except Exception as e:  # the wheel's errors share no base class
        raise IpcError(f"iceoryx2 config {path}: {_why(e)}") from e


def create_node(name: str, config: iox.config.Config | None) -> iox.Node:
    """A node for this process. Its termination-signal handling is off: iceoryx2 reports
    captured signals through ``Node.wait``, which a client never calls, so SIGINT and SIGTERM
    stay the Python program's own (Ctrl-C raises ``KeyboardInterrupt``, even mid-wait)."""
    builder = (
        iox.NodeBuilder.new()
        .name(iox.NodeName.new(name))
        .signal_handling_mode(iox.SignalHandlingMode.Disabled)
    )
    if config is not None:
        builder = builder.config(config)
    try:
        return builder.create(iox.ServiceType.Ipc)
    except Exception as e:
        raise IpcError(f"creating the iceoryx2 node: {_why(e)}") from e


def _why(e: Exception) -> str:
    """The wheel's exceptions carry their iceoryx2 error variant as the first argument."""
    return str(e.args[0]) if e.args else type(e).__name__


class Endpoint:
    """One open endpoint: a client port of its request-response service, the request-ready
    notifier, and (unless spinning) a response-ready listener named after the reply tag, so
    the server wakes only this client.

    It only ever *opens* services: a client must not create them, since whoever creates a
    service fixes its limits, and a created service would hide a missing server.
    """

    def __init__(
        self,
        node: iox.Node,
        names: wire.EndpointNames,
        request_type: type,
        response_type: type,
        reply_tag: int,
        wait: str,
        spin: float,
    ) -> None:
        self.names = names
        #: Names this endpoint's listener (and what a request's ``reply_tag`` must carry).
        self.reply_tag = reply_tag
        self.spin = spin if wait == "hybrid" else (math.inf if wait == "spin" else 0.0)
        self.wake_code = wire.WAKE_NONE if wait == "spin" else wire.WAKE_TAGGED
        self._response_size = ctypes.sizeof(response_type)
        # The request-response service and its client port, released on their own by
        # ``release_rpc``; then the events, kept as long as the endpoint.
        self._rpc: list = []
        self._events: list = []
        self._client = None
        self._listener = None
        try:
            # The request-response service first: on a missing server it fails at once,
            # before anything else was opened.
            rpc = self._open(
                self._rpc,
                names.rpc,
                node.service_builder(iox.ServiceName.new(names.rpc)).request_response(
                    request_type, response_type
                ),
            )
            self._client = _keep(self._rpc, rpc.client_builder().create())
            request_ready = self._open(
                self._events,
                names.request_ready,
                node.service_builder(iox.ServiceName.new(names.request_ready)).event(),
            )
            self._notifier = _keep(self._events, request_ready.notifier_builder().create())
            self._request_id = iox.EventId.new(names.request_id)
            if wait != "spin":
                response_ready = self._open(
                    self._events,
                    names.response_ready,
                    node.service_builder(iox.ServiceName.new(names.response_ready)).event(),
                )
                port_name = iox.PortName.new(wire.listener_name(reply_tag))
                self._listener = _keep(
                    self._events, response_ready.listener_builder().name(port_name).create()
                )
        except IkdError:
            self.close()
            raise
        except Exception as e:
            self.close()
            raise UnusableError(f"'{names.rpc}' cannot be used: {_why(e)}") from e

    @staticmethod
    def _open(into: list, name: str, builder):
        """Opens a service; a missing one means no server, anything else an unusable one
        (another protocol version's payload types, or exhausted limits)."""
        try:
            return _keep(into, builder.open())
        except Exception as e:
            why = _why(e)
            if why in _OPEN_MEANS_NO_SERVER:
                raise NoServerError(f"no server for '{name}': {why}") from e
            raise UnusableError(f"'{name}' cannot be used: {why}") from e

    def release_rpc(self) -> None:
        """Releases the client port and the request-response service now, keeping the events
        (a step connection needs them no more after attaching: the port counts against the
        attach service's client ports)."""
        self._client = None
        _release(self._rpc)

    def close(self) -> None:
        """Releases every port and service now (ports before the services they belong to)."""
        self._client = self._listener = None
        _release(self._events)
        _release(self._rpc)

    def notify(self) -> None:
        """Wakes the server (it may be asleep on the request-ready event). A lost wake-up
        only costs latency: the server sweeps every endpoint regularly."""
        with contextlib.suppress(Exception):
            self._notifier.notify_with_custom_event_id(self._request_id)

    def send(self, request: ctypes.Structure) -> iox.PendingResponse:
        """Sends a copy of ``request`` and wakes the server. Raises ``NoServerError`` if no
        server port is connected (iceoryx2's send succeeds even then)."""
        if self._client is None:
            raise IpcError(f"'{self.names.rpc}': the client port was released")
        try:
            pending = self._client.send_copy(request)
        except Exception as e:
            raise IpcError(f"sending to '{self.names.rpc}': {_why(e)}") from e
        if pending.number_of_server_connections == 0:
            pending.delete()
            raise NoServerError(f"no server for '{self.names.rpc}': no server is connected")
        self.notify()
        return pending

    def take(self, response: iox.Response, into: ctypes.Structure) -> None:
        """Copies a response out of shared memory into ``into`` and releases its slot."""
        ctypes.memmove(ctypes.addressof(into), response.payload_ptr, self._response_size)
        response.delete()

    def wait_for(self, deadline: float, poll: Callable[[], T | None]) -> T | None:
        """Calls ``poll`` until it returns a value, or returns ``None`` at ``deadline`` (a
        ``time.perf_counter`` value). Polls for ``spin`` seconds (yielding the CPU between
        polls), then sleeps on the response-ready event."""
        spin_until = time.perf_counter() + self.spin
        while True:
            value = poll()
            if value is not None:
                return value
            now = time.perf_counter()
            if now >= deadline:
                return None
            if self._listener is not None and now >= spin_until:
                # A stale wake-up (for a response already polled) ends this wait early; the
                # loop then simply polls again.
                try:
                    self._listener.timed_wait(iox.Duration.from_secs_f64(deadline - now))
                except Exception as e:
                    raise IpcError(f"waiting on '{self.names.response_ready}': {_why(e)}") from e
            else:
                _yield_cpu()


class Boards:
    """A connection's two blackboards, which the client creates (they live as long as it
    does): the request board, with the one writer of its entry, and the reply board, with its
    one reader. Each holds one entry (key 0 of key type ``u64``), all zeros at first.

    The server opens both when it is attached, reads ``StepRequest``s from the first and
    writes ``StepResponse``s on the second; a board holds a value, not a queue.
    """

    def __init__(self, node: iox.Node, names: wire.BoardNames) -> None:
        self.names = names
        self._reply_size = ctypes.sizeof(wire.StepResponse)
        self._request_board = self._reply_board = None
        self._writer = self._request_entry = None
        self._reader = self._reply_entry = self._reply_config = self._last = None
        try:
            self._request_board = _create_board(node, names.request, wire.StepRequest())
            self._writer = self._request_board.writer_builder().create()
            self._request_entry = self._writer.entry(_BOARD_KEY, wire.StepRequest)
            self._reply_board = _create_board(node, names.reply, wire.StepResponse())
            self._reader = self._reply_board.reader_builder().create()
            self._reply_entry = self._reader.entry(_BOARD_KEY, wire.StepResponse)
            self._reply_config = self._reply_board.dynamic_config
            # The value as last read: its generation tells whether the entry changed since.
            self._last = self._reply_entry.get()
        except Exception as e:
            self.close()
            raise IpcError(
                f"creating the boards '{names.request}', '{names.reply}': {_why(e)}"
            ) from e

    @property
    def writers(self) -> int:
        """The reply board's number of writers: 1 while a server serves it, 0 before the
        server attached and after it let go (it shut down, or dead-node cleanup removed a
        killed server's writer)."""
        return self._reply_config.number_of_writers

    def write(self, request: wire.StepRequest) -> None:
        """Replaces the request board's value with a copy of ``request``."""
        try:
            self._request_entry.update_with_copy(request)
        except Exception as e:
            raise IpcError(f"writing to '{self.names.request}': {_why(e)}") from e

    def read(self, into: wire.StepResponse) -> bool:
        """Copies the reply board's value into ``into`` if it changed since the last read
        (its generation counter moved); ``False`` (and ``into`` untouched) otherwise."""
        entry = self._reply_entry
        if entry.is_up_to_date(self._last):
            return False
        self._last = value = entry.get()
        ctypes.memmove(ctypes.addressof(into), value.data, self._reply_size)
        return True

    def close(self) -> None:
        """Releases both boards now: handles before ports before services. The wheel's
        read handle has no ``delete()``; it holds its reader and service until it is freed,
        which CPython does as soon as the last reference (here) goes. Every handle and port
        is forgotten here, since using a deleted one aborts the process."""
        entry, self._request_entry = self._request_entry, None
        if entry is not None:
            entry.delete()
        self._last = self._reply_entry = self._reply_config = None
        for attr in ("_writer", "_request_board", "_reader", "_reply_board"):
            port = getattr(self, attr)
            setattr(self, attr, None)
            if port is not None:
                port.delete()


def _create_board(node: iox.Node, name: str, initial: ctypes.Structure):
    """Creates a board with one entry (key 0, the value ``initial``) and the protocol's
    limits: one reader, four nodes (one writer is all a blackboard ever allows)."""
    return (
        node.service_builder(iox.ServiceName.new(name))
        .blackboard_creator(_BoardKey)
        .max_readers(wire.BOARD_MAX_READERS)
        .max_nodes(wire.BOARD_MAX_NODES)
        .add(_BOARD_KEY, initial)
        .create()
    )


class StepConnection:
    """One connection to an instance: a fresh reply tag, its two boards, the request-ready
    notifier and (unless spinning) its response-ready listener.

    Opening it sends the attach request (``NoServerError`` when nothing serves the
    instance); ``wait_attached`` then waits for the answer, as long as the caller allows, so
    that a slow answer (the server opens both boards first: milliseconds, more than a short
    step timeout) may be awaited over several calls. Once attached, the attach service is
    released: steps need only the boards and the events.
    """

    def __init__(self, node: iox.Node, instance: str, wait: str, spin: float) -> None:
        self.reply_tag = new_reply_tag()
        self.names = wire.EndpointNames.step(instance)
        self.endpoint = Endpoint(
            node, self.names, wire.AttachRequest, wire.AttachResponse, self.reply_tag, wait, spin
        )
        self.wake_code = self.endpoint.wake_code
        self.attached = False
        self.boards: Boards | None = None
        self._pending = None
        self._response = wire.AttachResponse()
        try:
            # The boards first: the server opens them as soon as it reads the request.
            self.boards = Boards(node, wire.BoardNames.of(instance, self.reply_tag))
            request = wire.AttachRequest(
                version=wire.PROTOCOL_VERSION, wake=self.wake_code, reply_tag=self.reply_tag
            )
            self._pending = self.endpoint.send(request)
        except BaseException:
            self.close()
            raise
        #: When the attach request was sent (``time.perf_counter``).
        self.sent_at = time.perf_counter()

    def _poll_attach(self) -> wire.AttachResponse | None:
        pending = self._pending
        connected = pending.is_connected
        sample = pending.receive()
        if sample is not None:
            self.endpoint.take(sample, self._response)
            return self._response
        if not connected:
            raise NoServerError(
                f"no server for '{self.names.rpc}': the server dropped the attach request "
                "unanswered (it shut down)"
            )
        return None

    def wait_attached(self, deadline: float) -> bool:
        """Waits until ``deadline`` (a ``time.perf_counter`` value) for the attach answer;
        ``True`` once attached, ``False`` if it has not come yet (wait again later, or give
        up and close). Raises ``NoServerError`` when the server dropped the request, the
        ``RefusedError`` of the server's status when it refused (``TooManyClientsError``,
        ``NoBoardsError``, ``BadVersionError``), ``ProtocolError`` for an answer to another
        request: the connection is useless then, close it."""
        if self.attached:
            return True
        response = self.endpoint.wait_for(deadline, self._poll_attach)
        if response is None:
            return False
        self._pending.delete()
        self._pending = None
        if response.status != wire.STATUS_OK:
            raise refusal(response.status, wire.text(response.detail))
        if response.version != wire.PROTOCOL_VERSION or response.reply_tag != self.reply_tag:
            raise ProtocolError(
                f"attached reply tag {self.reply_tag:#x} (version {wire.PROTOCOL_VERSION}), "
                f"got reply tag {response.reply_tag:#x} (version {response.version})"
            )
        # Its one client port counts against the attach service's: let it go.
        self.endpoint.release_rpc()
        self.attached = True
        return True

    @property
    def served(self) -> bool:
        """Whether a server holds the reply board's writer. ``False`` before attaching and
        once the server let go (shut down, or killed and then cleaned up as a dead node):
        nothing can answer on the boards then."""
        return self.boards.writers > 0

    def send(self, request: wire.StepRequest) -> None:
        """Writes ``request`` on the request board and wakes the server."""
        self.boards.write(request)
        self.endpoint.notify()

    def close(self) -> None:
        """Releases the pending attach, the boards, ports and services now. The server lets
        go of its side of the boards when it sees the request board's writer gone (at its
        next dead-node cleanup, or when another client needs the place)."""
        pending, self._pending = self._pending, None
        if pending is not None:
            pending.delete()
        if self.boards is not None:
            self.boards.close()
        self.endpoint.close()


def _keep(into: list, port):
    """Remembers a service or port so that ``_release`` frees it, newest first."""
    into.append(port)
    return port


def _release(ports: list) -> None:
    """Frees remembered ports and services, newest first. Ports and blackboard services have
    ``delete()``; the wheel's request-response and event services have none and are freed
    when their last reference goes."""
    while ports:
        port = ports.pop()
        delete = getattr(port, "delete", None)
        if delete is not None:
            delete()
