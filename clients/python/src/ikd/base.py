"""``BaseClient``: the calls on one instance that do not depend on how the bytes travel.

The local ``Client`` (iceoryx2 shared memory) and the ``RemoteClient`` (Zenoh) send the same
wire structs and get the same answers, so encoding a call, checking an answer's status and
seq, and turning it into a result live here once; each transport supplies only the exchange
of one request for one response and the instance's description.
"""

from __future__ import annotations

import abc
import math
from typing import Iterable, Sequence

from . import wire
from .errors import ProtocolError, refusal
from .request import ModeArg, encode, encode_pose
from .result import InstanceDescription, PoseResult, StepResult


class BaseClient(abc.ABC):
    """The calls of a client of one instance; subclasses carry the requests.

    ``timeout`` (s) bounds each wait for an answer (a pose solve waits its time budget
    beyond it).
    """

    instance: str
    timeout: float

    def __init__(self, instance: str, timeout: float) -> None:
        self.instance = instance
        self.timeout = timeout
        #: The instance's task labels once described (for ``weighted`` rows named by label).
        self._task: list[str] | None = None

    @abc.abstractmethod
    def call(self, request: wire.StepRequest) -> wire.StepResponse:
        """Sends a wire request as given (only ``seq``, ``wake`` and ``reply_tag`` are set
        here) and returns the server's response whatever its status."""

    @abc.abstractmethod
    def _call_pose(self, request: wire.PoseRequest) -> wire.PoseResponse:
        """Sends a pose request (``seq``, ``wake`` and ``reply_tag`` set here), waiting
        ``pose_wait(request)`` s at most, and returns the answer whatever its status, its
        version and seq checked."""

    @abc.abstractmethod
    def describe(self, timeout: float | None = None) -> InstanceDescription:
        """The served description of this client's instance (task labels, joint ranges,
        rate); ``timeout`` defaults to the client's."""

    @abc.abstractmethod
    def close(self) -> None:
        """Releases what the client holds now; the client is unusable afterwards."""

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def step(
        self,
        q: Sequence[float],
        dx: Sequence[float],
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
    ) -> StepResult:
        """One weighted DLS step at joint positions ``q`` for the task increment ``dx``
        (= ẋ·δt, in the instance's task components, see ``describe().task``).

        Every override left ``None`` keeps the instance profile's setting: ``mode``
        (``"pinv"``, ``"dls"``, ``"wdls"``), ``dt`` (control period, s), ``lambda_`` (fixed
        damping), ``lambda_max`` (region damping), ``epsilon`` (singular-region size),
        ``w_min`` (region weighting), ``weights`` (fixed task weights, one per row) and
        ``weighted`` (rows, by index or label, whose weight follows the region law). On a
        redundant arm: ``joint_weights`` (how readily each joint moves, one per joint),
        ``limit_avoidance`` (null-space gain, 1/s) and ``posture`` (a q the null space pulls
        towards, with ``posture_gain``, 1/s); the result's ``dq_task`` and ``dq_null`` are the
        two parts of ``dq``.

        Raises the ``RefusedError`` subclass of the server's status for a refused request,
        ``IkdTimeoutError`` when no response arrives in time, ``NoServerError`` when no server
        serves the instance (and the transport's own errors: see the client class).
        """
        request = encode(
            q,
            dx,
            self._task_labels,
            mode=mode,
            dt=dt,
            lambda_=lambda_,
            lambda_max=lambda_max,
            epsilon=epsilon,
            w_min=w_min,
            weights=weights,
            weighted=weighted,
            joint_weights=joint_weights,
            limit_avoidance=limit_avoidance,
            posture=posture,
            posture_gain=posture_gain,
        )
        response = self.call(request)
        if response.status != wire.STATUS_OK:
            raise refusal(response.status, wire.text(response.detail))
        return StepResult.from_wire(response)

    def ik(
        self,
        position: Sequence[float],
        rotation: Sequence[Sequence[float]] | Sequence[float],
        seed: Sequence[float] | None = None,
        *,
        tolerance: float = 1e-5,
        timeout_ms: float = 5.0,
        max_restarts: int | None = None,
        max_iterations: int = 100,
    ) -> PoseResult:
        """Joint positions that bring the tip to ``position`` (m, base frame) with
        ``rotation`` (the rotation matrix base ← tip: three rows, or nine numbers row by
        row), solved on the server's pose workers, never on the thread that serves steps.

        The search starts from ``seed`` (default: the middle of the joint ranges), stops
        once the position and rotation errors are below ``tolerance`` (m and rad), and
        restarts from stored joint positions near the target, then random ones (at most
        ``max_restarts`` times; default: as often as the budget allows) within a time budget of ``timeout_ms`` (capped by the
        server's ``--pose-max-ms``). The defaults are TRAC-IK's. The same request gives the
        same answer. A result that did not converge is returned, not raised: check
        ``converged`` (its ``q`` is the best found).

        Raises ``BusyError`` when the server's pose queue is full, the ``RefusedError``
        subclass of its status for a bad request (``NonFiniteError``, ``InvalidSettingError``
        for a rotation that is not one or a tolerance <= 0, ``WrongJointCountError`` for a
        seed of the wrong length, ``OutOfRangeError`` for a seed outside the ranges),
        ``IkdTimeoutError`` when no answer comes within the client's timeout beyond the
        budget, ``NoServerError`` when no server serves the instance.
        """
        request = encode_pose(
            position,
            rotation,
            seed,
            tolerance=tolerance,
            timeout_ms=timeout_ms,
            max_restarts=max_restarts,
            max_iterations=max_iterations,
        )
        response = self._call_pose(request)
        if response.status != wire.STATUS_OK:
            raise refusal(response.status, wire.text(response.detail))
        return PoseResult.from_wire(response)

    def pose_wait(self, request: wire.PoseRequest) -> float:
        """How long a pose call waits (s): the solve's budget, then the client's timeout (a
        budget that is not a positive finite number is the server's to refuse, at once)."""
        budget = request.timeout_ms / 1e3 if 0 < request.timeout_ms < math.inf else 0.0
        return budget + self.timeout

    def _task_labels(self) -> list[str]:
        """The instance's task labels, asked once (for ``weighted`` rows named by label)."""
        if self._task is None:
            self._task = self.describe().task
        return self._task


def check_answer(what: str, sent_seq: int, version: int, seq: int) -> None:
    """Raises ``ProtocolError`` unless an answer has this protocol version and echoes the
    request's seq (else it answers another request, or comes from another version)."""
    if version != wire.PROTOCOL_VERSION or seq != sent_seq:
        raise ProtocolError(
            f"sent {what} {sent_seq} (version {wire.PROTOCOL_VERSION}), got the answer to "
            f"{seq} (version {version})"
        )
