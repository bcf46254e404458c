"""Exceptions. Every failure of the client derives from ``IkdError``; a refusal by the server
raises the ``RefusedError`` subclass of its wire status, so a control loop can catch exactly
the faults it knows how to handle (e.g. ``OutOfRangeError``) and let the rest propagate.
"""

from __future__ import annotations


class IkdError(Exception):
    """Base class of every ikd client error."""


class NoServerError(IkdError):
    """No server serves the instance: not started, shut down, or its services are gone.
    The next call tries to connect again."""


class IkdTimeoutError(IkdError, TimeoutError):
    """No response within the timeout: the server is dead (iceoryx2 does not notice a killed
    process; only this timeout does), stopped or overloaded. The next call reconnects."""


class UnusableError(IkdError):
    """The service exists but cannot be used: another protocol version (payload types differ)
    or its limits (clients, nodes) are exhausted."""


class ProtocolError(IkdError):
    """A response that does not belong to the request (wrong seq or protocol version)."""


class InputError(IkdError, ValueError):
    """Arguments the client cannot put on the wire: more joints or task rows than the wire
    carries, an unknown mode or task label, an invalid instance name, a remote address
    without a cell that several cells serve. (What the wire can carry is checked by the
    server, which answers with a ``RefusedError``.)"""


class IpcError(IkdError):
    """The transport itself failed: iceoryx2 (config, node, send, wait), or for a remote
    client Zenoh (config, session, query) or the remote bridge, whose error reply is the
    message (a payload it could not read, an instance it does not serve, a failure of its
    own local client)."""


class RefusedError(IkdError):
    """The server refused the request; ``status`` is the wire code, ``detail`` its reason."""

    status: int = -1
    status_name: str = "unknown"

    def __init__(self, detail: str, status: int | None = None) -> None:
        if status is not None:
            self.status = status
        self.detail = detail
        super().__init__(f"refused ({self.status_name}, status {self.status}): {detail}")


class BadVersionError(RefusedError):
    """The request's protocol version is not the server's."""

    status, status_name = 1, "bad_version"


class WrongJointCountError(RefusedError):
    """``q`` does not have the instance's joint count."""

    status, status_name = 2, "wrong_joint_count"


class WrongTaskSizeError(RefusedError):
    """``dx`` does not have the instance's task size."""

    status, status_name = 3, "wrong_task_size"


class NonFiniteError(RefusedError):
    """A used number (q, dx, dt or an override) is NaN or infinite."""

    status, status_name = 4, "non_finite"


class InvalidSettingError(RefusedError):
    """A setting is out of its domain, or two overrides exclude each other."""

    status, status_name = 5, "invalid_setting"


class OutOfRangeError(RefusedError):
    """A joint position is outside its range."""

    status, status_name = 6, "out_of_range"


class UnknownModeError(RefusedError):
    """The requested mode is not one the server knows."""

    status, status_name = 7, "unknown_mode"


class InternalError(RefusedError):
    """The solver failed on valid input (e.g. a non-converging SVD)."""

    status, status_name = 8, "internal"


class TooManyClientsError(RefusedError):
    """(Attaching) the instance already serves as many clients as it allows
    (``ikd serve --max-clients``). Nothing stays connected; the next call tries again."""

    status, status_name = 9, "too_many_clients"


class NoBoardsError(RefusedError):
    """(Attaching) the server could not open the client's request and reply boards (missing,
    or of another layout or limits). Nothing stays connected; the next call tries again."""

    status, status_name = 10, "no_boards"


class BusyError(RefusedError):
    """(Pose) the server's pose queue is full: nothing was solved. Ask again later, or start
    the server with more ``--pose-workers`` or a longer ``--pose-queue``."""

    status, status_name = 11, "busy"


class UnknownStatusError(RefusedError):
    """A status code this client version does not define (a newer server)."""


#: The refusal class of every status code this version defines (0 = OK has none).
REFUSALS: dict[int, type[RefusedError]] = {
    cls.status: cls
    for cls in (
        BadVersionError,
        WrongJointCountError,
        WrongTaskSizeError,
        NonFiniteError,
        InvalidSettingError,
        OutOfRangeError,
        UnknownModeError,
        InternalError,
        TooManyClientsError,
        NoBoardsError,
        BusyError,
    )
}


def refusal(status: int, detail: str) -> RefusedError:
    """The exception for a non-OK status."""
    cls = REFUSALS.get(status)
    if cls is None:
        return UnknownStatusError(detail, status)
    return cls(detail)
