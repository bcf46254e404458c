"""The iceoryx2 side of a client: the namespace, the node, and one open endpoint.

An ikd endpoint is three iceoryx2 services (see ``docs/protocol.md``): the request-response
service, the *request-ready* event (one service shared by every endpoint, notified with the
endpoint's request id as the event id) the client notifies so a sleeping server wakes up, and
a *response-ready* event the server notifies so a sleeping client wakes up. A client port
cannot be waited on directly, hence the events.

Everything here releases shared-memory slots explicitly (``.delete()``) instead of leaving it
to the garbage collector: the server's QoS allows only a few requests in flight per client, so
one forgotten pending response per step would exhaust them within a handful of steps.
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
from .errors import IkdError, InputError, IpcError, NoServerError, UnusableError

#: Environment variable naming the iceoryx2 config file, the same one ``ikd serve`` reads.
CONFIG_ENV = "IKD_ICEORYX_CONFIG"

#: How long to poll before sleeping on the response-ready event under ``wait="hybrid"``. A
#: TR400 round trip from Python takes about 7 µs (p99 about 11 µs) against a release server;
#: catching it by polling saves a wake-up (15-60 µs), while a slow or dead server costs no
#: CPU after this.
DEFAULT_SPIN = 50e-6

WAIT_STRATEGIES = ("spin", "event", "hybrid")

_OPEN_MEANS_NO_SERVER = {"DoesNotExist", "IsMarkedForDestruction", "HangsInCreation"}
_reply_counter = itertools.count(1)

T = TypeVar("T")


def new_reply_tag() -> int:
    """A reply tag unique among live processes: the pid and a per-process counter."""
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
    """One open endpoint: a client port, the request-ready notifier, and (unless spinning) a
    response-ready listener named after the reply tag, so the server wakes only this client.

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
        self.spin = spin if wait == "hybrid" else (float("inf") if wait == "spin" else 0.0)
        self.wake_code = wire.WAKE_NONE if wait == "spin" else wire.WAKE_TAGGED
        self._response_size = ctypes.sizeof(response_type)
        self._ports: list = []
        try:
            rpc = self._open(
                names.rpc,
                node.service_builder(iox.ServiceName.new(names.rpc)).request_response(
                    request_type, response_type
                ),
            )
            self._client = self._keep(rpc.client_builder().create())
            request_ready = self._open(
                names.request_ready,
                node.service_builder(iox.ServiceName.new(names.request_ready)).event(),
            )
            self._notifier = self._keep(request_ready.notifier_builder().create())
            self._request_id = iox.EventId.new(names.request_id)
            self._listener = None
            if wait != "spin":
                response_ready = self._open(
                    names.response_ready,
                    node.service_builder(iox.ServiceName.new(names.response_ready)).event(),
                )
                port_name = iox.PortName.new(wire.listener_name(reply_tag))
                self._listener = self._keep(
                    response_ready.listener_builder().name(port_name).create()
                )
        except IkdError:
            self.close()
            raise
        except Exception as e:
            self.close()
            raise UnusableError(f"'{names.rpc}' cannot be used: {_why(e)}") from e

    def _open(self, name: str, builder):
        """Opens a service; a missing one means no server, anything else an unusable one
        (another protocol version's payload types, or exhausted limits)."""
        try:
            return self._keep(builder.open())
        except Exception as e:
            why = _why(e)
            if why in _OPEN_MEANS_NO_SERVER:
                raise NoServerError(f"no server for '{name}': {why}") from e
            raise UnusableError(f"'{name}' cannot be used: {why}") from e

    def _keep(self, port):
        """Remembers a service or port so that ``close`` releases it, newest first."""
        self._ports.append(port)
        return port

    def close(self) -> None:
        """Releases every port and service now (ports before the services they belong to)."""
        while self._ports:
            port = self._ports.pop()
            delete = getattr(port, "delete", None)
            if delete is not None:
                delete()

    def send(self, request: ctypes.Structure) -> iox.PendingResponse:
        """Sends a copy of ``request`` and wakes the server. Raises ``NoServerError`` if no
        server port is connected (iceoryx2's send succeeds even then)."""
        try:
            pending = self._client.send_copy(request)
        except Exception as e:
            raise IpcError(f"sending to '{self.names.rpc}': {_why(e)}") from e
        if pending.number_of_server_connections == 0:
            pending.delete()
            raise NoServerError(f"no server for '{self.names.rpc}': no server is connected")
        # A lost wake-up only costs latency: the server sweeps every endpoint regularly.
        with contextlib.suppress(Exception):
            self._notifier.notify_with_custom_event_id(self._request_id)
        return pending

    def take(self, response: iox.Response, into: ctypes.Structure) -> None:
        """Copies a response out of shared memory into ``into`` and releases its slot."""
        ctypes.memmove(ctypes.addressof(into), response.payload_ptr, self._response_size)
        response.delete()

    def wait_for(self, deadline: float, poll: Callable[[], T | None]) -> T | None:
        """Calls ``poll`` until it returns a value, or returns ``None`` at ``deadline`` (a
        ``time.perf_counter`` value). Polls for ``spin`` seconds, then sleeps on the
        response-ready event."""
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
