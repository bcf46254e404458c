"""No shared-memory slot, board, port or node outlives its use.

The server's QoS limits are small (``docs/protocol.md``: 1 request in flight per attach or
discovery client, 16 client ports per attach service, 12 attached clients per instance, 96
nodes per service) and exceeding one is an error, not a wait. So a client leaking one
pending response per request, or one port, board or node per client, fails within a few
calls; these tests run far more calls than the limits, and first show that the limits are
really enforced, so that passing means "nothing leaks" rather than "nothing is checked".
"""

from __future__ import annotations

import pytest

import ikd
from ikd import transport, wire

from conftest import SHM_DIR, TR400_DX, TR400_Q0
from protocol_doc import ProtocolDoc

STEPS = 10_000
DOC = ProtocolDoc()


def shm_files(namespace) -> set:
    return {p.name for p in SHM_DIR.glob(f"{namespace.prefix}*")}


@pytest.mark.parametrize(
    "names, request_type, response_type, limit",
    [
        (
            wire.EndpointNames.step("tr400"),
            wire.AttachRequest,
            wire.AttachResponse,
            "requests in flight per client, attach",
        ),
        (
            wire.EndpointNames.discovery(),
            wire.DiscoveryRequest,
            wire.DiscoveryResponse,
            "requests in flight per client, discovery",
        ),
    ],
    ids=["attach", "discovery"],
)
def test_held_pending_responses_hit_the_in_flight_limit(
    server, names, request_type, response_type, limit
):
    """What a leak would look like: requests whose pending responses are kept."""
    limit = DOC.limit(limit)
    node = transport.create_node("leak-probe", transport.load_config(server.namespace.config))
    endpoint = transport.Endpoint(
        node, names, request_type, response_type, transport.new_reply_tag(), "spin", 0.0
    )
    request = request_type(version=wire.PROTOCOL_VERSION)
    held = [endpoint.send(request) for _ in range(limit)]
    with pytest.raises(ikd.IpcError, match="ExceedsMaxActiveRequests"):
        endpoint.send(request)
    for pending in held:
        pending.delete()
    endpoint.send(request).delete()  # released: sending works again
    endpoint.close()


@pytest.mark.parametrize("wait", ["spin", "hybrid"])
def test_many_steps_release_every_slot(server, wait):
    with server.client(wait=wait) as client:
        first = client.step(TR400_Q0, TR400_DX)
        files = shm_files(server.namespace)
        for _ in range(STEPS - 1):
            last = client.step(TR400_Q0, TR400_DX)
        # Segments and connections are set up once: stepping creates no shared memory. (Files
        # may vanish meanwhile: the server reclaims connections of clients closed before.)
        created = shm_files(server.namespace) - files
        assert not created, f"stepping created shared memory: {sorted(created)}"
    assert last.seq == first.seq + STEPS - 1
    assert last.instance_seq >= first.instance_seq + STEPS - 1


def test_closed_clients_release_their_ports_and_nodes(server):
    """More clients than the service accepts ports, nodes or attached clients, all kept
    referenced (so the garbage collector cannot help): only ``close`` can make room."""
    clients = DOC.limit("client ports per attach service")
    attached = DOC.limit("attached clients per instance")
    nodes = DOC.limit("nodes (processes) per service")
    kept = []
    for _ in range(max(clients, attached, nodes) + 10):
        client = server.client()
        client.step(TR400_Q0, TR400_DX)
        client.close()
        kept.append(client)
    with pytest.raises(ikd.InputError, match="closed"):
        kept[0].step(TR400_Q0, TR400_DX)


def test_failed_calls_release_their_slots(server):
    """Refusals and input errors on the hot path leave nothing borrowed either."""
    with server.client() as client:
        for _ in range(100):
            with pytest.raises(ikd.OutOfRangeError):
                client.step([0.0, 2.0, 0.0, 0.0, 0.0], TR400_DX)
            with pytest.raises(ikd.InputError):
                client.step([0.0] * 17, TR400_DX)
        client.step(TR400_Q0, TR400_DX)
