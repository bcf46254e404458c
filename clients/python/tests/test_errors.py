"""Every error status the server can answer, each as its own exception class; the client-side
input errors; and a missing server or instance."""

from __future__ import annotations

import math
import time

import pytest

import ikd
from ikd import errors, transport, wire
from ikd.request import encode

from conftest import TR400_DX, TR400_Q0, Namespace
from protocol_doc import ProtocolDoc

NAN, INF = math.nan, math.inf

# (step() arguments, expected exception): every status but BAD_VERSION, which step() cannot
# produce (it always sends the client's version), and INTERNAL, which no known request produces; several
# causes of INVALID_SETTING.
REFUSED_STEPS = [
    ({"q": TR400_Q0[:4]}, ikd.WrongJointCountError),
    ({"dx": TR400_DX + [0.0]}, ikd.WrongTaskSizeError),
    ({"q": [NAN] + TR400_Q0[1:]}, ikd.NonFiniteError),
    ({"dx": [INF] + TR400_DX[1:]}, ikd.NonFiniteError),
    ({"dt": NAN}, ikd.NonFiniteError),
    ({"lambda_": INF}, ikd.NonFiniteError),
    ({"weights": [1, 1, NAN, 1, 1]}, ikd.NonFiniteError),
    ({"lambda_": -1.0}, ikd.InvalidSettingError),
    ({"lambda_max": -0.1}, ikd.InvalidSettingError),
    ({"lambda_": 0.1, "lambda_max": 0.1}, ikd.InvalidSettingError),
    ({"epsilon": 0.0}, ikd.InvalidSettingError),
    ({"w_min": 1.5}, ikd.InvalidSettingError),
    ({"w_min": 0.0}, ikd.InvalidSettingError),
    ({"weights": [1, 1, 0, 1, 1]}, ikd.InvalidSettingError),
    ({"weights": [1] * 5, "w_min": 0.5}, ikd.InvalidSettingError),
    ({"weights": [1] * 5, "weighted": [1]}, ikd.InvalidSettingError),
    ({"weighted": [5]}, ikd.InvalidSettingError),  # the TR400 task has rows 0-4
    ({"dt": -0.01}, ikd.InvalidSettingError),
    ({"q": [0.0, 1.5, 0.1, -0.1, 1.17]}, ikd.OutOfRangeError),  # joint 2 range ±1.2
    ({"mode": 9}, ikd.UnknownModeError),
    # Weights this large overflow W·J's squared norm (and so the SVD): refused as a setting.
    ({"weights": [1e308] * 5}, ikd.InvalidSettingError),
]


@pytest.mark.parametrize("kwargs, expected", REFUSED_STEPS)
def test_a_refused_step_raises_its_status_class(server, kwargs, expected):
    args = {"q": TR400_Q0, "dx": TR400_DX, **kwargs}
    with server.client() as client:
        with pytest.raises(expected) as caught:
            client.step(**args)
        # A refusal is an answer, not a connection failure: the client is still connected.
        client.step(TR400_Q0, TR400_DX)
    error = caught.value
    assert type(error) is expected
    assert isinstance(error, ikd.RefusedError) and isinstance(error, ikd.IkdError)
    assert error.status == expected.status and error.detail
    assert error.status_name in str(error) and error.detail in str(error)


def test_bad_version_is_refused(server):
    request = encode(TR400_Q0, TR400_DX, list)
    request.version = wire.PROTOCOL_VERSION + 1
    with server.client() as client:
        response = client.call(request)
    assert response.status == ikd.BadVersionError.status
    error = errors.refusal(response.status, wire.text(response.detail))
    assert type(error) is ikd.BadVersionError
    assert str(wire.PROTOCOL_VERSION + 1) in error.detail


def test_undefined_override_bits_are_refused(server):
    request = encode(TR400_Q0, TR400_DX, list)
    request.overrides = 1 << 20
    with server.client() as client:
        assert client.call(request).status == ikd.InvalidSettingError.status


def attach_raw(server, request: wire.AttachRequest, boards: bool) -> wire.AttachResponse:
    """Sends one attach request as given (with the boards of its reply tag created first
    when ``boards``) and returns the server's answer."""
    node = transport.create_node("attach-probe", transport.load_config(server.namespace.config))
    endpoint = transport.Endpoint(
        node,
        wire.EndpointNames.step("tr400"),
        wire.AttachRequest,
        wire.AttachResponse,
        request.reply_tag,
        "spin",
        0.0,
    )
    created = (
        transport.Boards(node, wire.BoardNames.of("tr400", request.reply_tag)) if boards else None
    )
    response = wire.AttachResponse()
    pending = endpoint.send(request)

    def poll():
        sample = pending.receive()
        if sample is None:
            return None
        endpoint.take(sample, response)
        return response

    try:
        assert endpoint.wait_for(time.perf_counter() + 2.0, poll) is response, "no answer"
    finally:
        pending.delete()
        if created is not None:
            created.close()
        endpoint.close()
    return response


def test_attaching_without_boards_is_refused(server):
    tag = transport.new_reply_tag()
    request = wire.AttachRequest(version=wire.PROTOCOL_VERSION, reply_tag=tag)
    response = attach_raw(server, request, boards=False)
    assert (response.version, response.reply_tag) == (wire.PROTOCOL_VERSION, tag)
    error = errors.refusal(response.status, wire.text(response.detail))
    assert type(error) is ikd.NoBoardsError and error.status == 10 and error.detail


def test_attaching_with_another_version_is_refused(server):
    tag = transport.new_reply_tag()
    request = wire.AttachRequest(version=wire.PROTOCOL_VERSION + 1, reply_tag=tag)
    response = attach_raw(server, request, boards=True)
    assert (response.version, response.reply_tag) == (wire.PROTOCOL_VERSION, tag)
    error = errors.refusal(response.status, wire.text(response.detail))
    assert type(error) is ikd.BadVersionError
    assert str(wire.PROTOCOL_VERSION + 1) in error.detail


def test_too_many_clients_are_refused_until_one_lets_go(server):
    """The instance's attached clients are limited; a closed client's place is freed at the
    server's next dead-node cleanup (every second), and a refused client keeps nothing."""
    limit = ProtocolDoc().limit("attached clients per instance")
    # "irb": no other test of this module attaches it, so no closed client of theirs still
    # holds a place.
    clients = [server.client("irb") for _ in range(limit)]
    try:
        # A spinning client: it needs no response-ready listener, whose limit (the attach
        # service's client ports, as many as the attached clients) the others use up.
        with pytest.raises(ikd.TooManyClientsError) as caught:
            server.client("irb", wait="spin")
        assert caught.value.status == 9 and caught.value.detail
        for client in clients:  # the refusal cost the attached clients nothing
            client.step([0.2, -0.3, 0.4, 0.5, 0.6, -0.7], [0.0] * 6)
        clients.pop().close()
        deadline = time.monotonic() + 5.0
        while True:
            try:
                clients.append(server.client("irb", wait="spin"))
                break
            except ikd.TooManyClientsError:
                assert time.monotonic() < deadline, "the closed client's place was not freed"
                time.sleep(0.05)
        clients[-1].step([0.2, -0.3, 0.4, 0.5, 0.6, -0.7], [0.0] * 6)
    finally:
        for client in clients:
            client.close()


def test_an_undefined_status_still_raises_a_refusal():
    error = errors.refusal(42, "from a newer server")
    assert type(error) is ikd.UnknownStatusError
    assert error.status == 42 and isinstance(error, ikd.RefusedError)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"q": [0.0] * (wire.MAX_JOINTS + 1)},
        {"dx": [0.0] * (wire.MAX_TASK_ROWS + 1)},
        {"q": ["zero"] * 5},
        {"mode": "fastest"},
        {"weighted": ["lin w base"]},
        {"weighted": [40]},
    ],
)
def test_what_the_wire_cannot_carry_is_an_input_error(server, kwargs):
    args = {"q": TR400_Q0, "dx": TR400_DX, **kwargs}
    with server.client() as client, pytest.raises(ikd.InputError):
        client.step(**args)
    assert issubclass(ikd.InputError, ValueError)


def test_bad_client_arguments(server):
    with pytest.raises(ikd.InputError):
        server.client("no/slash")
    with pytest.raises(ikd.InputError):
        server.client(wait="sometimes")
    with pytest.raises(ikd.InputError):
        server.client(timeout=0)
    with pytest.raises(ikd.IpcError):
        ikd.Client("tr400", config="/nonexistent/iceoryx2.toml")


def test_an_instance_nobody_serves(server):
    with pytest.raises(ikd.NoServerError):
        server.client("nobody")


def test_no_server_at_all():
    """A namespace where no server ever ran: connecting and listing fail at once."""
    empty = Namespace()
    try:
        with pytest.raises(ikd.NoServerError):
            ikd.Client("tr400", timeout=0.2, config=empty.config)
        with pytest.raises(ikd.NoServerError):
            ikd.list_instances(empty.config, timeout=0.2)
    finally:
        empty.remove()


def test_every_error_derives_from_ikd_error():
    for name in ikd.__all__:
        obj = getattr(ikd, name)
        if isinstance(obj, type) and issubclass(obj, BaseException):
            assert issubclass(obj, ikd.IkdError), name
    assert issubclass(ikd.IkdTimeoutError, TimeoutError)
