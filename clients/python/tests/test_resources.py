"""No shared-memory slot, port or node outlives its use.

The server's QoS limits are small (``docs/protocol.md``: 2 requests in flight per client, 16
client ports, 96 nodes per service) and exceeding one is an error, not a wait. So a client
leaking one pending response per step, or one port or node per client, fails within a few
calls; these tests run far more calls than the limits, and first show that the limits are
really enforced, so that passing means "nothing leaks" rather than "nothing is checked".
"""

from __future__ import annotations

import pytest

import ikd
from ikd import transport, wire
from ikd.request import encode

from conftest import SHM_DIR, TR400_DX, TR400_Q0
from protocol_doc import ProtocolDoc

STEPS = 10_000
DOC = ProtocolDoc()


def shm_files(namespace) -> set:
    return {p.name for p in SHM_DIR.glob(f"{namespace.prefix}*")}


def test_held_pending_responses_hit_the_in_flight_limit(server):
    """What a leak would look like: requests whose pending responses are kept."""
    limit = DOC.limit("requests in flight per client, step")
    node = transport.create_node("leak-probe", transport.load_config(server.namespace.config))
    endpoint = transport.Endpoint(
        node,
        wire.EndpointNames.step("tr400"),
        wire.StepRequest,
        wire.StepResponse,
        transport.new_reply_tag(),
        "spin",
        0.0,
    )
    request = encode(TR400_Q0, TR400_DX, list)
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
    """More clients than the service accepts ports or nodes, all kept referenced (so the
    garbage collector cannot help): only ``close`` can make room."""
    clients = DOC.limit("client ports per step service")
    nodes = DOC.limit("nodes (processes) per service")
    kept = []
    for _ in range(max(clients, nodes) + 10):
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
