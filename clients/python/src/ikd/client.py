"""``Client``: steps one served instance over shared memory, and solves poses on it."""

from __future__ import annotations

import time

from . import transport, wire
from .base import BaseClient, check_answer
from .discovery import discover
from .errors import (
    IkdError,
    IkdTimeoutError,
    InputError,
    IpcError,
    NoServerError,
)
from .result import InstanceDescription

#: Failures after which the connection is dropped and the next call opens it afresh.
_CONNECTION_LOST = (NoServerError, IkdTimeoutError, IpcError)


class Client(BaseClient):
    """A connection to one instance: attached once through ``ikd/<instance>/attach``, then
    stepping on two blackboards of its own; pose solves (``ik``) go to
    ``ikd/<instance>/pose``, opened at the first.

    It survives its server: after a timeout or a lost server it drops its boards and ports,
    cleans up dead nodes, and the next call connects afresh (a new reply tag, new boards, a
    new attach), so the same client resumes once a server serves the instance again (e.g.
    after ``ikd serve`` was killed and restarted). A call that finds its server gone before
    it starts (the server let go of the boards since the last call) connects afresh at once.

    ``timeout`` (s) bounds each wait of a call: for the response, and, when the call has to
    connect, for the attach answer before it. An attach answer that has not come by then is
    awaited again by the next calls, for ``transport.ATTACH_PATIENCE`` (1 s) in all, before
    the client gives up on it; creating a client waits that long (or ``timeout``, if longer)
    for it. ``config`` is the path of the iceoryx2 config file of the server's namespace
    (default ``$IKD_ICEORYX_CONFIG``, else iceoryx2's own lookup). ``wait`` is ``"spin"``
    (poll: lowest latency, burns a core), ``"event"`` (sleep on the response-ready event at
    once) or ``"hybrid"`` (poll ``spin`` s, then sleep).

    A call that has to connect may also raise the refusal of its attach
    (``TooManyClientsError``, ``NoBoardsError``).

    Not thread-safe: use one client per thread (and one instance per controlled arm).
    """

    def __init__(
        self,
        instance: str,
        timeout: float = 0.5,
        *,
        config: str | None = None,
        wait: str = "hybrid",
        spin: float = transport.DEFAULT_SPIN,
    ) -> None:
        transport.check_wait(wait, timeout)
        super().__init__(instance, timeout)
        self._names = wire.EndpointNames.step(instance)
        self._wait, self._spin = wait, spin
        self._node = transport.create_node("ikd-py-client", transport.load_config(config))
        # Increasing over the client's life, hence over each connection's too (the protocol
        # asks for a seq greater than the connection's last one).
        self._seq = 0
        self._connection: transport.StepConnection | None = None
        self._response = wire.StepResponse()
        self._pose: transport.Endpoint | None = None
        self._pose_seq = 0
        # A missing server is reported now, not at the first step; the attach answer is
        # awaited longer than a step's (the server opens the boards first).
        try:
            self._connect(max(timeout, transport.ATTACH_PATIENCE))
        except BaseException:
            self.close()
            raise

    def _live_node(self):
        if self._node is None:
            raise InputError(f"the client of '{self.instance}' is closed")
        return self._node

    def _connect(self, wait: float) -> transport.StepConnection:
        """The attached connection, attaching afresh if there is none or its server let go;
        waits up to ``wait`` s for the attach answer."""
        node = self._live_node()
        connection = self._connection
        if connection is not None and connection.attached and not connection.served:
            # The server let go of the boards since the last call (it shut down, or it was
            # killed and dead-node cleanup removed its writer): nothing can answer on them,
            # so attach afresh rather than fail a step that a server may well answer now.
            self._disconnect()
            connection = None
        if connection is None:
            connection = transport.StepConnection(node, self.instance, self._wait, self._spin)
            self._connection = connection
        if connection.attached:
            return connection
        try:
            attached = connection.wait_attached(time.perf_counter() + wait)
        except IkdError:  # no server, a refusal, a foreign answer: this attach is over
            self._connection = None
            connection.close()
            raise
        if not attached:
            raise IkdTimeoutError(
                f"'{self._names.rpc}' has not answered the attach request within "
                f"{time.perf_counter() - connection.sent_at:.3f} s: the server is dead "
                "(iceoryx2 does not notice a killed server), stopped or overloaded"
            )
        return connection

    def _still_attaching(self) -> bool:
        """Whether an unanswered attach is young enough to be awaited by the next call."""
        connection = self._connection
        return (
            connection is not None
            and not connection.attached
            and time.perf_counter() - connection.sent_at < transport.ATTACH_PATIENCE
        )

    def _disconnect(self) -> None:
        """Forgets the connection after a failure. Dead nodes (a killed server) are cleaned
        up so the next open sees only live servers; this costs tens of µs, only on failures."""
        if self._connection is not None:
            self._connection.close()
            self._connection = None
        if self._node is not None:
            self._node.try_cleanup_dead_nodes()

    def close(self) -> None:
        """Releases the boards, ports and the node now rather than when the client is
        garbage-collected (the server's limits count them); the client is unusable
        afterwards."""
        if self._connection is not None:
            self._connection.close()
            self._connection = None
        self._close_pose()
        self._node = None  # the binding has no Node.delete(): dropping it frees it

    def _close_pose(self) -> None:
        if self._pose is not None:
            self._pose.close()
            self._pose = None

    def call(self, request: wire.StepRequest) -> wire.StepResponse:
        """Sends a wire request as given (only ``seq``, ``wake`` and ``reply_tag`` are set
        here) and returns the server's response whatever its status. The returned struct is
        the client's own buffer, overwritten by the next call: copy what you keep."""
        try:
            return self._exchange(request)
        except _CONNECTION_LOST:
            if not self._still_attaching():
                self._disconnect()
            raise

    def _exchange(self, request: wire.StepRequest) -> wire.StepResponse:
        connection = self._connect(self.timeout)
        # The timeout bounds the wait for the response; a reconnect (a few ms of opening and
        # attaching, on the first call after a failure only) comes before it, and may take a
        # timeout of its own.
        deadline = time.perf_counter() + self.timeout
        self._seq += 1
        request.seq = self._seq
        request.reply_tag = connection.reply_tag
        request.wake = connection.wake_code
        boards = connection.boards
        response = self._response
        # One step in flight: the board holds the latest request only, and this one is
        # answered (or the connection dropped) before the next is written.
        connection.send(request)

        def poll() -> wire.StepResponse | None:
            # The writer count is read first: a server that shuts down lets go of the board
            # after its last answer, so a response written before that is then still seen.
            writers = boards.writers
            # An older seq answers a request given up on: ignored.
            if boards.read(response) and response.seq == request.seq:
                return response
            if writers == 0:
                raise NoServerError(
                    f"no server for '{self._names.rpc}': the server dropped the request "
                    "unanswered (it shut down)"
                )
            return None

        received = connection.endpoint.wait_for(deadline, poll)
        if received is None:
            raise IkdTimeoutError(
                f"no response from '{self._names.rpc}' within {self.timeout} s: the server "
                "is dead (iceoryx2 does not notice a killed server), stopped or overloaded"
            )
        check_answer("step", request.seq, response.version, response.seq)
        return response

    def _call_pose(self, request: wire.PoseRequest) -> wire.PoseResponse:
        try:
            return self._solve_pose(request)
        except _CONNECTION_LOST:
            self._close_pose()
            self._live_node().try_cleanup_dead_nodes()
            raise

    def _solve_pose(self, request: wire.PoseRequest) -> wire.PoseResponse:
        node = self._live_node()
        if self._pose is None:
            self._pose = transport.Endpoint(
                node,
                wire.EndpointNames.pose(self.instance),
                wire.PoseRequest,
                wire.PoseResponse,
                transport.new_reply_tag(),
                self._wait,
                self._spin,
            )
        endpoint = self._pose
        self._pose_seq += 1
        request.seq = self._pose_seq
        request.reply_tag = endpoint.reply_tag
        request.wake = endpoint.wake_code
        wait = self.pose_wait(request)
        deadline = time.perf_counter() + wait
        response = wire.PoseResponse()
        pending = endpoint.send(request)
        try:

            def poll() -> bool | None:
                # Connected first: the server lets go of the request right after answering,
                # so an answer sent before that is then seen.
                connected = pending.is_connected
                sample = pending.receive()
                if sample is not None:
                    endpoint.take(sample, response)
                    return True
                if not connected:
                    raise NoServerError(
                        f"no server for '{endpoint.names.rpc}': the server dropped the pose "
                        "request unanswered"
                    )
                return None

            if endpoint.wait_for(deadline, poll) is None:
                raise IkdTimeoutError(
                    f"no answer from '{endpoint.names.rpc}' within {wait:.3f} s: "
                    "the server is dead, stopped or overloaded"
                )
        finally:
            pending.delete()
        check_answer("pose request", request.seq, response.version, response.seq)
        return response

    def describe(self, timeout: float | None = None) -> InstanceDescription:
        """The served description of this client's instance (task labels, joint ranges,
        rate), asked through discovery; ``timeout`` defaults to the client's. Discovery opens
        its services on each call (a few ms): call it once, not in a control loop."""
        timeout = self.timeout if timeout is None else timeout
        found, silent = discover(
            self._live_node(), timeout, self._wait, self._spin, transport.new_reply_tag()
        )
        for description in found:
            if description.name == self.instance:
                return description
        if silent:
            raise IkdTimeoutError(
                f"'{self.instance}' not listed, and {silent} server(s) did not answer "
                f"discovery within {timeout} s"
            )
        raise NoServerError(f"no server lists the instance '{self.instance}'")
