"""What the client hands back: a step's result, a pose solve's and an instance's description,
as plain Python objects copied out of the wire structs (so no shared-memory slot stays borrowed by them).

Vectors are numpy arrays when numpy is installed (what a control loop computes with) and
lists otherwise, so the client itself needs nothing beyond iceoryx2.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from . import wire

try:
    import numpy as _np
except ImportError:  # numpy is optional
    _np = None

_IN_REGION, _SCALED, _CLIPPED = (
    int(f) for f in (wire.Flag.IN_REGION, wire.Flag.SCALED, wire.Flag.CLIPPED)
)


def _f64_index(struct: type, field: str) -> int:
    """Index of a field in the struct viewed as an array of f64 (every f64 field of the wire
    structs is 8-byte aligned)."""
    return getattr(struct, field).offset // 8


_RESULT_VECTORS = tuple(
    (name, _f64_index(wire.StepResponse, name))
    for name in (
        "dq",
        "singular_values",
        "weights",
        "achieved_dx",
        "task_error",
        "degenerate_direction",
        "dq_task",
        "dq_null",
        "joint_weights",
    )
)


def _vectors(r: wire.StepResponse, lengths: tuple[int, ...]) -> list[Any]:
    """The result vectors of a response, each cut to its used length. With numpy they are
    views into one private copy of the response (one copy instead of nine)."""
    if _np is None:
        return [getattr(r, name)[:n] for (name, _), n in zip(_RESULT_VECTORS, lengths)]
    doubles = _np.frombuffer(wire.StepResponse.from_buffer_copy(r), dtype=_np.float64)
    return [doubles[i : i + n] for (_, i), n in zip(_RESULT_VECTORS, lengths)]


@dataclass(eq=False)  # == on numpy fields would be ambiguous: compare the fields you mean
class StepResult:
    """One computed step: the solver's full report plus the server's bookkeeping."""

    #: The joint increment δq (n entries): integrate it yourself, ``q += dq``.
    dq: Any
    #: Singular values of W·J, largest first (min(m, n) entries).
    singular_values: Any
    #: The diagonal of W used (m entries).
    weights: Any
    #: J·δq (m entries).
    achieved_dx: Any
    #: δx − J·δq (m entries).
    task_error: Any
    #: Output singular vector of the smallest singular value (m entries, largest entry > 0).
    degenerate_direction: Any
    #: δq's task part and null-space part before the range clip (n entries each;
    #: dq = dq_task + dq_null unless ``clipped``), and the joint weights used.
    dq_task: Any
    dq_null: Any
    joint_weights: Any
    #: The damping λ used (``lambda`` is a Python keyword).
    lambda_: float
    #: The estimate σ̂ of the smallest singular value.
    sigma_hat: float
    #: σ̃₁/σ̃ₖ; ``inf`` when σ̃ₖ = 0.
    condition_number: float
    #: Factor applied to δq for the joint speed limits (1 = none).
    velocity_scale: float
    #: σ̂ < ε: the singular-region policy (variable damping and weighting) was used.
    in_singular_region: bool
    #: δq was scaled down to the joint speed limits.
    scaled: bool
    #: δq was clipped to keep q + δq in range; ``clipped_joints`` says which joints.
    clipped: bool
    clipped_joints: list[int]
    #: The request's sequence number, and where it fell in the instance's request order
    #: (the solver warm-starts from the instance's previous step).
    seq: int
    instance_seq: int
    #: Server time spent on the request, ns.
    solve_ns: int

    @classmethod
    def from_wire(cls, r: wire.StepResponse) -> StepResult:
        n, m = min(r.n_joints, wire.MAX_JOINTS), min(r.n_rows, wire.MAX_TASK_ROWS)
        flags, clipped = r.flags, r.clipped_joints
        (dq, singular_values, weights, achieved, error, degenerate, task, null, joint_weights) = (
            _vectors(r, (n, min(m, n), m, m, m, m, n, n, n))
        )
        return cls(
            dq,
            singular_values,
            weights,
            achieved,
            error,
            degenerate,
            task,
            null,
            joint_weights,
            getattr(r, "lambda"),
            r.sigma_hat,
            r.condition_number,
            r.velocity_scale,
            bool(flags & _IN_REGION),
            bool(flags & _SCALED),
            bool(flags & _CLIPPED),
            [j for j in range(n) if clipped >> j & 1] if clipped else [],
            r.seq,
            r.instance_seq,
            r.solve_ns,
        )


@dataclass(frozen=True)
class JointRange:
    """Position range and speed limit of one joint (±inf / inf when unlimited)."""

    lower: float
    upper: float
    velocity: float


@dataclass(frozen=True)
class InstanceDescription:
    """One served instance, as its server describes it."""

    name: str
    profile: str
    #: Task component labels in row order, e.g. ``"ang y tool"``; ``"?"`` for a code this
    #: client does not know.
    task: list[str]
    joints: list[JointRange]
    #: The URDF names of the joints, in the order of ``q``.
    joint_names: list[str]
    #: The robot's control rate; 1 / rate_hz is the default δt.
    rate_hz: float
    #: Process id of the server that serves it.
    server_pid: int

    @property
    def n_joints(self) -> int:
        return len(self.joints)

    @property
    def n_rows(self) -> int:
        return len(self.task)

    @classmethod
    def from_wire(cls, info: wire.InstanceInfo, server_pid: int) -> InstanceDescription:
        n, m = min(info.n_joints, wire.MAX_JOINTS), min(info.n_rows, wire.MAX_TASK_ROWS)
        labels = wire.TASK_LABELS
        return cls(
            name=wire.text(info.name),
            profile=wire.text(info.profile),
            task=[labels[c] if 0 < c < len(labels) else "?" for c in info.task[:m]],
            joints=[JointRange(info.lower[j], info.upper[j], info.velocity[j]) for j in range(n)],
            joint_names=[wire.text(info.joint_names[j]) for j in range(n)],
            rate_hz=info.rate_hz,
            server_pid=server_pid,
        )


_STOPS = {int(s): s.name.lower() for s in wire.Stop}


@dataclass(eq=False)
class PoseResult:
    """One pose solve: the joint positions found and how the search went."""

    #: The solution, or when not converged the best joint positions found (n entries, within
    #: the ranges).
    q: Any
    #: The position and rotation errors are within the tolerance asked for.
    converged: bool
    #: Why the solve ended: ``"converged"``, ``"timed_out"`` or ``"out_of_restarts"``.
    stop: str
    #: Position error of ``q`` (m).
    position_error: float
    #: Rotation error of ``q`` (rad).
    rotation_error: float
    #: Iterations (evaluations of FK and J) over all attempts.
    iterations: int
    #: Attempts after the seed's (restarts from random joint positions).
    restarts: int
    #: Server time spent on the request (checks and solve), ns.
    solve_ns: int

    @classmethod
    def from_wire(cls, r: wire.PoseResponse) -> PoseResult:
        n = min(r.n_joints, wire.MAX_JOINTS)
        q = list(r.q[:n])
        return cls(
            q=_np.array(q) if _np is not None else q,
            converged=bool(r.converged),
            stop=_STOPS.get(r.stop, "unknown"),
            position_error=r.position_error,
            rotation_error=r.rotation_error,
            iterations=r.iterations,
            restarts=r.restarts,
            solve_ns=r.solve_ns,
        )
