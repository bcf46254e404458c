"""Encoding a step call (``q``, ``dx`` and keyword overrides) into a ``wire.StepRequest``, and
a pose call (target, seed, options) into a ``wire.PoseRequest``.

Only what the wire cannot carry is refused here (``InputError``). Everything it can carry is
sent as given and checked by the server, which knows the instance: a wrong joint count, a
negative λ or a NaN comes back as the matching ``RefusedError``, with the server's wording.
"""

from __future__ import annotations

from typing import Callable, Iterable, Sequence, Union

from . import wire
from .errors import InputError

_MODES = {m.name.lower(): int(m) for m in wire.Mode}
_WEIGHTED_MASK_BITS = 32

#: A mode by name (``"pinv"``, ``"dls"``, ``"wdls"``, ``"default"``) or by wire code.
ModeArg = Union[str, int, None]

(
    _LAMBDA,
    _LAMBDA_MAX,
    _EPSILON,
    _W_MIN,
    _WEIGHTS,
    _WEIGHTED,
    _JOINT_WEIGHTS,
    _LIMIT_AVOIDANCE,
    _POSTURE,
) = (int(b) for b in wire.Override)


def _fill(field, values: Sequence[float], what: str) -> int:
    """Copies ``values`` into a fixed-capacity wire array; returns how many were given."""
    n = len(values)
    if n > len(field):
        raise InputError(f"{what} has {n} entries; the wire carries at most {len(field)}")
    try:
        field[:n] = values
    except TypeError as e:
        raise InputError(f"{what} must hold numbers: {e}") from e
    return n


def _mode_code(mode: str | int) -> int:
    if isinstance(mode, str):
        code = _MODES.get(mode.lower())
        if code is None:
            raise InputError(f"mode {mode!r} is not one of {', '.join(_MODES)}")
        return code
    return int(mode)  # any number: the server refuses one it does not know


def _weighted_mask(rows: Iterable[int | str], task: Callable[[], Sequence[str]]) -> int:
    """The mask of the rows whose weight follows the region law, named by index or label."""
    mask = 0
    for row in rows:
        index = row
        if isinstance(row, str):
            labels = task()
            if row not in labels:
                raise InputError(f"task label {row!r} is not one of {list(labels)}")
            index = labels.index(row)
        if not 0 <= index < _WEIGHTED_MASK_BITS:
            raise InputError(f"weighted row {index} does not fit the 32-bit weighted_mask")
        mask |= 1 << index
    return mask


def encode(
    q: Sequence[float],
    dx: Sequence[float],
    task: Callable[[], Sequence[str]],
    *,
    mode: ModeArg = None,
    dt: float | None = None,
    lambda_: float | None = None,
    lambda_max: float | None = None,
    epsilon: float | None = None,
    w_min: float | None = None,
    weights: Sequence[float] | None = None,
    weighted: Iterable[int | str] | None = None,
    joint_weights: Sequence[float] | None = None,
    limit_avoidance: float | None = None,
    posture: Sequence[float] | None = None,
    posture_gain: float = 1.0,
) -> wire.StepRequest:
    """A step request; a ``None`` override keeps the instance profile's setting.

    ``task`` returns the instance's task labels; it is called only when ``weighted`` names a
    row by label, so that a plain step never costs a discovery round trip.
    """
    req = wire.StepRequest()
    req.version = wire.PROTOCOL_VERSION
    req.n_joints = _fill(req.q, q, "q")
    req.n_rows = _fill(req.dx, dx, "dx")
    # Plain ints and one test per override: this runs on every step of a control loop.
    bits = 0
    if mode is not None:
        req.mode = _mode_code(mode)
    if dt is not None:
        req.dt = dt
    if lambda_ is not None:
        bits |= _LAMBDA
        setattr(req, "lambda", lambda_)
    if lambda_max is not None:
        bits |= _LAMBDA_MAX
        req.lambda_max = lambda_max
    if epsilon is not None:
        bits |= _EPSILON
        req.epsilon = epsilon
    if w_min is not None:
        bits |= _W_MIN
        req.w_min = w_min
    if weights is not None:
        bits |= _WEIGHTS
        _fill(req.weights, weights, "weights")
    if weighted is not None:
        bits |= _WEIGHTED
        req.weighted_mask = _weighted_mask(weighted, task)
    if joint_weights is not None:
        bits |= _JOINT_WEIGHTS
        _fill(req.joint_weights, joint_weights, "joint_weights")
    if limit_avoidance is not None:
        bits |= _LIMIT_AVOIDANCE
        req.limit_avoidance = limit_avoidance
    if posture is not None:
        bits |= _POSTURE
        _fill(req.posture, posture, "posture")
        req.posture_gain = posture_gain
    req.overrides = bits
    return req


#: ``PoseRequest.max_restarts`` for "as many as the time budget allows".
_UNLIMITED_RESTARTS = 0xFFFF_FFFF


def _u32(value: int, what: str) -> int:
    if not isinstance(value, int) or not 0 <= value <= 0xFFFF_FFFF:
        raise InputError(f"{what} must be an integer in 0..=4294967295, got {value!r}")
    return value


def encode_pose(
    position: Sequence[float],
    rotation: Sequence[Sequence[float]] | Sequence[float],
    seed: Sequence[float] | None,
    *,
    tolerance: float,
    timeout_ms: float,
    max_restarts: int | None,
    max_iterations: int,
) -> wire.PoseRequest:
    """The wire request of a pose call (``version`` set; ``seq``, ``wake`` and ``reply_tag``
    are the connection's to set). ``rotation`` is three rows or nine numbers row by row."""
    request = wire.PoseRequest(version=wire.PROTOCOL_VERSION)
    if _fill(request.position, list(position), "position") != 3:
        raise InputError(f"position must have 3 entries, got {len(position)}")
    rows = list(rotation)
    try:
        flat = [x for row in rows for x in row] if len(rows) == 3 else rows
    except TypeError as e:
        raise InputError(f"rotation must be 3 rows of 3 or 9 numbers: {e}") from e
    if _fill(request.rotation, flat, "rotation") != 9:
        raise InputError(f"rotation must be 3 rows of 3 or 9 numbers, got {len(flat)} numbers")
    if seed is not None:
        request.n_joints = _fill(request.seed, list(seed), "seed")
    try:
        request.tolerance = tolerance
        request.timeout_ms = timeout_ms
    except TypeError as e:
        raise InputError(f"tolerance and timeout_ms must be numbers: {e}") from e
    request.max_restarts = _u32(
        _UNLIMITED_RESTARTS if max_restarts is None else max_restarts, "max_restarts"
    )
    request.max_iterations = _u32(max_iterations, "max_iterations")
    return request
