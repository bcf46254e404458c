"""The ikd wire protocol, version 4: payload structs, codes and service names.

Written from ``docs/protocol.md`` (the protocol's reference) and nothing else, so that this
module is what any foreign client would write. ``tests/test_protocol_doc.py`` parses that
page's tables and checks every struct, field offset, size, type name and code here against
them; the Rust side checks the same page against its types, which chains Rust ⇔ doc ⇔ Python.

Every struct is a C layout with explicit padding, so plain ``ctypes.Structure`` (natural
alignment, no ``_pack_``) reproduces it on the little-endian 64-bit machines ikd runs on.

The remote transport (``ikd serve --zenoh``) carries the same structs as their bytes; its key
expressions and its one struct of its own, ``RemoteDescription``, are the page's section
"Remote endpoints (Zenoh)".
"""

from __future__ import annotations

import ctypes
import enum
from typing import NamedTuple

from .errors import InputError

PROTOCOL_VERSION = 4
#: Joint capacity of a request or response (``q``, ``dq``, joint limits).
MAX_JOINTS = 16
#: Task-row capacity (the full twist: ``dx``, ``weights`` and the per-row results).
MAX_TASK_ROWS = 6
#: Capacity of ``StepResponse.detail``.
DETAIL_LEN = 96
#: Capacity of the instance and profile name fields (and longest instance name).
NAME_LEN = 32
#: Capacity of a joint name field (NUL terminator included when shorter).
JOINT_NAME_LEN = 64
#: Most instances one server lists in a discovery response.
MAX_INSTANCES = 64
#: Response-ready listeners are named this plus the reply tag in 16 lowercase hex digits.
LISTENER_NAME_PREFIX = "ikd-client-"
DISCOVERY_SERVICE = "ikd/discovery"
#: The event service every client notifies after sending a request, with its endpoint's
#: request id (``EndpointNames.request_id``) as the event id.
REQUEST_READY_SERVICE = "ikd/request-ready"
#: The event service a client notifies after sending a pose request, with the pose endpoint's
#: request id: only the server's pose thread listens to it.
POSE_REQUEST_READY_SERVICE = "ikd/pose-request-ready"
#: The request id of the discovery endpoint.
DISCOVERY_REQUEST_ID = 0
#: Step and pose endpoints' request ids are ``1 + fnv1a32(rpc) % STEP_REQUEST_IDS``, ``rpc``
#: the name of their request-response service.
STEP_REQUEST_IDS = 127
#: The key of the one entry of a client's request and reply boards (key type ``u64``).
BOARD_KEY = 0
#: Readers of a client's board: the server (request board) or the client (reply board).
BOARD_MAX_READERS = 1
#: Processes that may open a client's board: the client, its server, and room for a server
#: that died while attached and is still registered until dead-node cleanup.
BOARD_MAX_NODES = 4

_u8, _u32, _u64, _f64 = ctypes.c_uint8, ctypes.c_uint32, ctypes.c_uint64, ctypes.c_double


class Mode(enum.IntEnum):
    """``StepRequest.mode``."""

    DEFAULT = 0
    PINV = 1
    DLS = 2
    WDLS = 3


class Override(enum.IntFlag):
    """Bits of ``StepRequest.overrides``: which override value fields are used."""

    LAMBDA = 1
    LAMBDA_MAX = 2
    EPSILON = 4
    W_MIN = 8
    WEIGHTS = 16
    WEIGHTED = 32
    JOINT_WEIGHTS = 64
    LIMIT_AVOIDANCE = 128
    POSTURE = 256


class Wake(enum.IntEnum):
    """``wake`` of a request: how the server tells the client its response is ready."""

    NONE = 0
    TAGGED = 1
    BROADCAST = 2


class Flag(enum.IntFlag):
    """Bits of ``StepResponse.flags``."""

    IN_REGION = 1
    SCALED = 2
    CLIPPED = 4


class Stop(enum.IntEnum):
    """``PoseResponse.stop``: why a pose solve ended (0 when the request was refused)."""

    CONVERGED = 1
    TIMED_OUT = 2
    OUT_OF_RESTARTS = 3


#: ``status`` of a successful step; every other code is a refusal (see ``errors.REFUSALS``).
STATUS_OK = 0


#: Label of each task component code (``InstanceInfo.task``), indexed by code; 0 = unused row.
TASK_LABELS = (
    "",
    "lin x base",
    "lin y base",
    "lin z base",
    "ang x base",
    "ang y base",
    "ang z base",
    "lin x tool",
    "lin y tool",
    "lin z tool",
    "ang x tool",
    "ang y tool",
    "ang z tool",
)

WAKE_NONE = int(Wake.NONE)
WAKE_TAGGED = int(Wake.TAGGED)


class _Payload(ctypes.Structure):
    """A payload struct with the iceoryx2 type name the Python binding looks up: it calls
    ``type_name()`` on the class when one is defined, and that name must equal the Rust
    server's ``#[type_name]`` or opening the service fails."""

    TYPE_NAME = ""

    @classmethod
    def type_name(cls) -> str:
        return cls.TYPE_NAME


class AttachRequest(_Payload):
    TYPE_NAME = "ikd_attach_request_v4"
    _fields_ = [
        ("version", _u32),
        ("wake", _u32),
        ("reply_tag", _u64),
    ]


class AttachResponse(_Payload):
    TYPE_NAME = "ikd_attach_response_v4"
    _fields_ = [
        ("version", _u32),
        ("status", _u32),
        ("reply_tag", _u64),
        ("detail", _u8 * DETAIL_LEN),
    ]


class StepRequest(_Payload):
    TYPE_NAME = "ikd_step_request_v4"
    _fields_ = [
        ("version", _u32),
        ("n_joints", _u32),
        ("n_rows", _u32),
        ("mode", _u32),
        ("seq", _u64),
        ("reply_tag", _u64),
        ("wake", _u32),
        ("overrides", _u32),
        ("weighted_mask", _u32),
        ("_pad0", _u32),
        ("dt", _f64),
        ("lambda", _f64),
        ("lambda_max", _f64),
        ("epsilon", _f64),
        ("w_min", _f64),
        ("weights", _f64 * MAX_TASK_ROWS),
        ("dx", _f64 * MAX_TASK_ROWS),
        ("q", _f64 * MAX_JOINTS),
        ("joint_weights", _f64 * MAX_JOINTS),
        ("posture", _f64 * MAX_JOINTS),
        ("limit_avoidance", _f64),
        ("posture_gain", _f64),
    ]


class StepResponse(_Payload):
    TYPE_NAME = "ikd_step_response_v4"
    _fields_ = [
        ("version", _u32),
        ("status", _u32),
        ("seq", _u64),
        ("solve_ns", _u64),
        ("instance_seq", _u64),
        ("n_joints", _u32),
        ("n_rows", _u32),
        ("flags", _u32),
        ("clipped_joints", _u32),
        ("lambda", _f64),
        ("sigma_hat", _f64),
        ("condition_number", _f64),
        ("velocity_scale", _f64),
        ("dq", _f64 * MAX_JOINTS),
        ("singular_values", _f64 * MAX_TASK_ROWS),
        ("weights", _f64 * MAX_TASK_ROWS),
        ("achieved_dx", _f64 * MAX_TASK_ROWS),
        ("task_error", _f64 * MAX_TASK_ROWS),
        ("degenerate_direction", _f64 * MAX_TASK_ROWS),
        ("dq_task", _f64 * MAX_JOINTS),
        ("dq_null", _f64 * MAX_JOINTS),
        ("joint_weights", _f64 * MAX_JOINTS),
        ("detail", _u8 * DETAIL_LEN),
    ]


class PoseRequest(_Payload):
    TYPE_NAME = "ikd_pose_request_v4"
    _fields_ = [
        ("version", _u32),
        ("n_joints", _u32),
        ("seq", _u64),
        ("reply_tag", _u64),
        ("wake", _u32),
        ("max_iterations", _u32),
        ("max_restarts", _u32),
        ("_pad0", _u32),
        ("timeout_ms", _f64),
        ("tolerance", _f64),
        ("position", _f64 * 3),
        ("rotation", _f64 * 9),
        ("seed", _f64 * MAX_JOINTS),
    ]


class PoseResponse(_Payload):
    TYPE_NAME = "ikd_pose_response_v4"
    _fields_ = [
        ("version", _u32),
        ("status", _u32),
        ("seq", _u64),
        ("solve_ns", _u64),
        ("n_joints", _u32),
        ("stop", _u32),
        ("converged", _u32),
        ("iterations", _u32),
        ("restarts", _u32),
        ("_pad0", _u32),
        ("position_error", _f64),
        ("rotation_error", _f64),
        ("q", _f64 * MAX_JOINTS),
        ("detail", _u8 * DETAIL_LEN),
    ]


class DiscoveryRequest(_Payload):
    TYPE_NAME = "ikd_discovery_request_v4"
    _fields_ = [
        ("version", _u32),
        ("wake", _u32),
        ("seq", _u64),
        ("reply_tag", _u64),
    ]


class InstanceInfo(ctypes.Structure):
    """One served instance (an element of ``DiscoveryResponse.instances``; no type name)."""

    _fields_ = [
        ("name", _u8 * NAME_LEN),
        ("profile", _u8 * NAME_LEN),
        ("n_joints", _u32),
        ("n_rows", _u32),
        ("rate_hz", _f64),
        ("task", _u8 * MAX_TASK_ROWS),
        ("_pad0", _u8 * 2),
        ("lower", _f64 * MAX_JOINTS),
        ("upper", _f64 * MAX_JOINTS),
        ("velocity", _f64 * MAX_JOINTS),
        ("joint_names", (_u8 * JOINT_NAME_LEN) * MAX_JOINTS),
    ]


class RemoteDescription(ctypes.Structure):
    """The answer of a remote ``describe`` query: the instance as discovery lists it, and its
    server (no iceoryx2 type name: it travels over Zenoh only)."""

    _fields_ = [
        ("version", _u32),
        ("server_pid", _u32),
        ("info", InstanceInfo),
    ]


class DiscoveryResponse(_Payload):
    TYPE_NAME = "ikd_discovery_response_v4"
    _fields_ = [
        ("version", _u32),
        ("status", _u32),
        ("seq", _u64),
        ("server_pid", _u32),
        ("n_instances", _u32),
        ("instances", InstanceInfo * MAX_INSTANCES),
    ]


def text(field: ctypes.Array) -> str:
    """A NUL-padded UTF-8 field as text (all of it if it has no NUL); invalid UTF-8 is
    replaced rather than refused, since the bytes come from another process."""
    raw = bytes(field)
    end = raw.find(b"\0")
    return raw[: end if end >= 0 else len(raw)].decode("utf-8", errors="replace")


def fnv1a32(data: bytes) -> int:
    """32-bit FNV-1a (offset basis 2166136261, prime 16777619)."""
    h = 0x811C9DC5
    for byte in data:
        h = ((h ^ byte) * 0x01000193) & 0xFFFFFFFF
    return h


class EndpointNames(NamedTuple):
    """The three services of one endpoint (the request-ready one is shared): the
    request-response service (an instance's attach or pose service, or discovery) and its
    events."""

    rpc: str
    request_ready: str
    response_ready: str

    @property
    def request_id(self) -> int:
        """The event id to notify ``request_ready`` with after a request (a step written on
        a board, an attach, pose or discovery request)."""
        if self.rpc == DISCOVERY_SERVICE:
            return DISCOVERY_REQUEST_ID
        return 1 + fnv1a32(self.rpc.encode()) % STEP_REQUEST_IDS

    @classmethod
    def step(cls, instance: str) -> EndpointNames:
        """``ikd/<instance>/attach`` and its events; refuses a name the protocol forbids."""
        check_instance_name(instance)
        return cls(
            f"ikd/{instance}/attach", REQUEST_READY_SERVICE, f"ikd/{instance}/response-ready"
        )

    @classmethod
    def pose(cls, instance: str) -> EndpointNames:
        """``ikd/<instance>/pose``, announced on the pose request-ready service."""
        check_instance_name(instance)
        rpc = f"ikd/{instance}/pose"
        return cls(rpc, POSE_REQUEST_READY_SERVICE, f"{rpc}/response-ready")

    @classmethod
    def discovery(cls) -> EndpointNames:
        return cls(DISCOVERY_SERVICE, REQUEST_READY_SERVICE, f"{DISCOVERY_SERVICE}/response-ready")


class BoardNames(NamedTuple):
    """The two blackboards a client creates for one connection, named by its reply tag: it
    writes ``StepRequest``s on ``request`` and reads the server's ``StepResponse``s on
    ``reply``."""

    request: str
    reply: str

    @classmethod
    def of(cls, instance: str, reply_tag: int) -> BoardNames:
        check_instance_name(instance)
        base = f"ikd/{instance}/client/{reply_tag:016x}"
        return cls(f"{base}/request", f"{base}/reply")


_NAME_CHARS = frozenset("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-.")


def _valid_segment(name: str) -> bool:
    return 1 <= len(name.encode()) <= NAME_LEN and set(name) <= _NAME_CHARS


def _check_segment(name: str, what: str) -> None:
    if not _valid_segment(name):
        raise InputError(
            f"{what} name {name!r} is invalid: 1 to {NAME_LEN} ASCII letters, digits, "
            "'_', '-' or '.'"
        )


def check_instance_name(name: str) -> None:
    """Instance names are 1 to 32 bytes of ASCII letters, digits, ``_``, ``-`` and ``.``
    (one segment of a service name, and short enough for ``InstanceInfo.name``)."""
    _check_segment(name, "instance")


def check_cell_name(name: str) -> None:
    """Cell names follow the instance names' rules, so a cell is one Zenoh key segment
    without wildcards (``*``, ``$``) or separators."""
    _check_segment(name, "cell")


def listener_name(reply_tag: int) -> str:
    """The name of the response-ready listener a request with this reply tag wakes."""
    return f"{LISTENER_NAME_PREFIX}{reply_tag:016x}"


#: The first segment of every remote key expression.
REMOTE_ROOT = "ikd"
#: The liveliness selector matching every served instance of every cell.
REMOTE_DISCOVERY_SELECTOR = f"{REMOTE_ROOT}/*/*"


class RemoteKeys(NamedTuple):
    """The Zenoh keys of one instance served remotely: its liveliness token
    ``ikd/<cell>/<instance>`` (alive while served) and the queryables ``step``
    (``StepRequest`` → ``StepResponse``), ``ik`` (``PoseRequest`` → ``PoseResponse``) and
    ``describe`` (no payload → ``RemoteDescription``) below it."""

    liveliness: str
    step: str
    pose: str
    describe: str

    @classmethod
    def _below(cls, base: str) -> RemoteKeys:
        return cls(base, f"{base}/step", f"{base}/ik", f"{base}/describe")

    @classmethod
    def of(cls, cell: str, instance: str) -> RemoteKeys:
        """The keys of ``instance`` served by ``cell``; refuses names the protocol forbids."""
        check_cell_name(cell)
        check_instance_name(instance)
        return cls._below(f"{REMOTE_ROOT}/{cell}/{instance}")

    @classmethod
    def any_cell(cls, instance: str) -> RemoteKeys:
        """Selectors of every cell's keys of ``instance``, for an address without a cell."""
        check_instance_name(instance)
        return cls._below(f"{REMOTE_ROOT}/*/{instance}")


def parse_liveliness_key(key: str) -> tuple[str, str] | None:
    """``(cell, instance)`` of a liveliness key ``ikd/<cell>/<instance>``; ``None`` for any
    other key."""
    parts = key.split("/")
    if len(parts) != 3 or parts[0] != REMOTE_ROOT or not all(map(_valid_segment, parts[1:])):
        return None
    return parts[1], parts[2]
