"""Python client of ikd, the weighted damped-least-squares inverse-kinematics service.

Steps a served robot instance over iceoryx2 shared memory, with no Rust toolchain::

    import ikd

    with ikd.Client("tr400", timeout=0.1) as arm:
        result = arm.step(q, dx)          # overrides: mode, dt, lambda_, w_min, ...
        q += result.dq
        pose = arm.ik(position, rotation)  # joint positions for a tip pose

``RemoteClient`` makes the same calls on an instance that ``ikd serve --zenoh`` serves on
another machine (the ``remote`` extra: ``pip install 'ikd-client[remote]'``).

The wire layout, names and waiting rules are those of ``docs/protocol.md``.
"""

from .client import Client
from .discovery import list_instances
from .errors import (
    BadVersionError,
    BusyError,
    IkdError,
    IkdTimeoutError,
    InputError,
    InternalError,
    InvalidSettingError,
    IpcError,
    NoBoardsError,
    NonFiniteError,
    NoServerError,
    OutOfRangeError,
    ProtocolError,
    RefusedError,
    TooManyClientsError,
    UnknownModeError,
    UnknownStatusError,
    UnusableError,
    WrongJointCountError,
    WrongTaskSizeError,
)
from .remote import RemoteClient, RemoteInstance, list_remote_instances
from .result import InstanceDescription, JointRange, PoseResult, StepResult

__all__ = [
    "BadVersionError",
    "BusyError",
    "Client",
    "IkdError",
    "IkdTimeoutError",
    "InputError",
    "InstanceDescription",
    "InternalError",
    "InvalidSettingError",
    "IpcError",
    "JointRange",
    "NoBoardsError",
    "NoServerError",
    "NonFiniteError",
    "OutOfRangeError",
    "PoseResult",
    "ProtocolError",
    "RefusedError",
    "RemoteClient",
    "RemoteInstance",
    "StepResult",
    "TooManyClientsError",
    "UnknownModeError",
    "UnknownStatusError",
    "UnusableError",
    "WrongJointCountError",
    "WrongTaskSizeError",
    "list_instances",
    "list_remote_instances",
]
