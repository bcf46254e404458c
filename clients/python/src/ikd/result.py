"""What the client hands back: a step's result and an instance's description, as plain Python
objects copied out of the wire structs (so no shared-memory slot stays borrowed by them).

Vectors are numpy arrays when numpy is installed (what a control loop computes with) and
lists otherwise, so the client itself needs nothing beyond iceoryx2.
"""

from __future__ import annotations

import ctypes
from dataclasses import dataclass
from typing import Any, List

from . import wire

try:
    import numpy as _np
except ImportError:  # numpy is optional
    _np = None

#: Whether vectors are numpy arrays.
HAS_NUMPY = _np is not None


def vector(field: ctypes.Array, n: int) -> Any:
    """The first ``n`` entries of a wire ``f64`` array, copied."""
    if _np is not None:
        return _np.frombuffer(field, dtype=_np.float64, count=n).copy()
    return field[:n]


@dataclass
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
    clipped_joints: List[int]
    #: The request's sequence number, and where it fell in the instance's request order
    #: (the solver warm-starts from the instance's previous step).
    seq: int
    instance_seq: int
    #: Server time spent on the request, ns.
    solve_ns: int

    @classmethod
    def from_wire(cls, r: wire.StepResponse) -> StepResult:
        n, m = min(r.n_joints, wire.MAX_JOINTS), min(r.n_rows, wire.MAX_TASK_ROWS)
        flags = r.flags
        return cls(
            dq=vector(r.dq, n),
            singular_values=vector(r.singular_values, min(m, n)),
            weights=vector(r.weights, m),
            achieved_dx=vector(r.achieved_dx, m),
            task_error=vector(r.task_error, m),
            degenerate_direction=vector(r.degenerate_direction, m),
            lambda_=getattr(r, "lambda"),
            sigma_hat=r.sigma_hat,
            condition_number=r.condition_number,
            velocity_scale=r.velocity_scale,
            in_singular_region=bool(flags & wire.Flag.IN_REGION),
            scaled=bool(flags & wire.Flag.SCALED),
            clipped=bool(flags & wire.Flag.CLIPPED),
            clipped_joints=[j for j in range(n) if r.clipped_joints >> j & 1],
            seq=r.seq,
            instance_seq=r.instance_seq,
            solve_ns=r.solve_ns,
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
    task: List[str]
    joints: List[JointRange]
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
            rate_hz=info.rate_hz,
            server_pid=server_pid,
        )
