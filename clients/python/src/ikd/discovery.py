"""Listing the served instances through the discovery endpoint (``ikd/discovery``).

Every running server answers one discovery request with the instances it owns; the client
gathers the answers of all servers connected when it sent. A killed server still counts as
connected and never answers, so the gathering ends at the timeout with what the live servers
said instead of failing.
"""

from __future__ import annotations

import time

import iceoryx2 as iox

from . import transport, wire
from .result import InstanceDescription


def discover(
    node: iox.Node, timeout: float, wait: str, spin: float, reply_tag: int
) -> tuple[list[InstanceDescription], int]:
    """The instances of every server answering within ``timeout`` (sorted by name), and how
    many connected servers stayed silent (dead, or slower than the timeout)."""
    endpoint = transport.Endpoint(
        node,
        wire.EndpointNames.discovery(),
        wire.DiscoveryRequest,
        wire.DiscoveryResponse,
        reply_tag,
        wait,
        spin,
    )
    found: list[InstanceDescription] = []
    try:
        request = wire.DiscoveryRequest(
            version=wire.PROTOCOL_VERSION, wake=endpoint.wake_code, seq=1, reply_tag=reply_tag
        )
        # The timeout bounds the wait for answers; opening the services came before it.
        deadline = time.perf_counter() + timeout
        pending = endpoint.send(request)
        servers = pending.number_of_server_connections
        answers = 0
        response = wire.DiscoveryResponse()

        def gather() -> bool | None:
            nonlocal answers
            while True:
                sample = pending.receive()
                if sample is None:
                    return True if answers >= servers else None
                endpoint.take(sample, response)
                answers += 1
                if response.status == wire.STATUS_OK and response.seq == request.seq:
                    infos = response.instances[: min(response.n_instances, wire.MAX_INSTANCES)]
                    found.extend(
                        InstanceDescription.from_wire(info, response.server_pid) for info in infos
                    )

        try:
            endpoint.wait_for(deadline, gather)
        finally:
            pending.delete()
    finally:
        endpoint.close()
    return sorted(found, key=lambda d: d.name), servers - answers


def list_instances(
    config: str | None = None,
    timeout: float = 0.5,
    wait: str = "hybrid",
    spin: float = transport.DEFAULT_SPIN,
) -> list[InstanceDescription]:
    """The instances of every running server in the namespace ``config`` selects (a path to
    an iceoryx2 config file; default ``$IKD_ICEORYX_CONFIG``, else iceoryx2's own lookup).

    Servers that do not answer within ``timeout`` (s) are left out rather than failing the
    list. Raises ``NoServerError`` when no server runs at all. Uses a node of its own; see
    ``Client.describe`` to ask through an existing client.
    """
    transport.check_wait(wait, timeout)
    node = transport.create_node("ikd-py-discover", transport.load_config(config))
    return discover(node, timeout, wait, spin, transport.new_reply_tag())[0]
