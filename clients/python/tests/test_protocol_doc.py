"""``ikd.wire`` against ``docs/protocol.md``: every struct, field, offset, size, type name and
code. The Rust wire crate is checked against the same page (``protocol_doc.rs``), so this
closes the chain Rust ⇔ doc ⇔ Python without either side reading the other."""

from __future__ import annotations

import ctypes
import re

import iceoryx2 as iox
import pytest

from ikd import errors, wire

from protocol_doc import ProtocolDoc

SCALARS = {
    "u8": ctypes.c_uint8,
    "u32": ctypes.c_uint32,
    "u64": ctypes.c_uint64,
    "f64": ctypes.c_double,
}

DOC = ProtocolDoc()
STRUCTS = DOC.structs()


def doc_ctype(doc_type: str):
    """The ctypes type a doc type (``u32``, ``f64[16]``, ``InstanceInfo[64]``, ``u8[64][16]``:
    16 arrays of 64 bytes) stands for."""
    match = re.fullmatch(r"(\w+)((?:\[\d+\])*)", doc_type)
    assert match, doc_type
    base, dims = match.groups()
    ctype = SCALARS.get(base) or getattr(wire, base)
    for length in re.findall(r"\d+", dims):
        ctype = ctype * int(length)
    return ctype


def shape(ctype) -> tuple:
    """A ctypes type as comparable data: arrays by element and length."""
    if issubclass(ctype, ctypes.Array):
        return (shape(ctype._type_), ctype._length_)
    return (ctype,)


def test_the_doc_documents_every_wire_struct_and_only_those():
    ours = {
        name
        for name, obj in vars(wire).items()
        if isinstance(obj, type) and issubclass(obj, ctypes.Structure) and not name.startswith("_")
    }
    assert set(STRUCTS) == ours
    assert len(STRUCTS) == 10


@pytest.mark.parametrize("name", sorted(STRUCTS))
def test_struct_layout_matches_the_doc(name):
    doc = STRUCTS[name]
    cls = getattr(wire, name)
    assert [f.name for f in doc.fields] == [f[0] for f in cls._fields_], "field order"
    declared = dict(cls._fields_)
    for field in doc.fields:
        ours = getattr(cls, field.name)
        assert (ours.offset, ours.size) == (field.offset, field.size), field.name
        assert shape(declared[field.name]) == shape(doc_ctype(field.type)), field.name
    assert ctypes.sizeof(cls) == doc.size
    assert ctypes.alignment(cls) == doc.alignment
    # The doc promises no implicit padding: fields tile the struct.
    ends = [f.offset + f.size for f in doc.fields]
    assert [f.offset for f in doc.fields[1:]] == ends[:-1] and ends[-1] == doc.size


@pytest.mark.parametrize("name", sorted(STRUCTS))
def test_payload_type_names_match_the_doc(name):
    doc, cls = STRUCTS[name], getattr(wire, name)
    if doc.type_name is None:
        assert not hasattr(cls, "type_name"), "a nested struct needs no iceoryx2 type name"
    else:
        assert cls.type_name() == doc.type_name


def test_protocol_version_and_capacities():
    assert re.search(r"^# The ikd wire protocol \(version (\d+)\)", DOC.text, re.M).group(1) == str(
        wire.PROTOCOL_VERSION
    )
    fields = {f.name: f for f in STRUCTS["StepRequest"].fields}
    assert fields["q"].type == f"f64[{wire.MAX_JOINTS}]"
    assert fields["dx"].type == f"f64[{wire.MAX_TASK_ROWS}]"
    response = {f.name: f for f in STRUCTS["StepResponse"].fields}
    assert response["detail"].type == f"u8[{wire.DETAIL_LEN}]"
    info = {f.name: f for f in STRUCTS["InstanceInfo"].fields}
    assert info["name"].type == f"u8[{wire.NAME_LEN}]"
    pose = {f.name: f for f in STRUCTS["PoseRequest"].fields}
    assert pose["seed"].type == f"f64[{wire.MAX_JOINTS}]"
    discovery = {f.name: f for f in STRUCTS["DiscoveryResponse"].fields}
    assert discovery["instances"].type == f"InstanceInfo[{wire.MAX_INSTANCES}]"


@pytest.mark.parametrize(
    "caption, enum",
    [
        ("Modes", wire.Mode),
        ("Override bits", wire.Override),
        ("Wake codes", wire.Wake),
        ("Result flags", wire.Flag),
        ("Stop reasons", wire.Stop),
    ],
)
def test_codes_match_the_doc(caption, enum):
    assert DOC.codes(caption) == {int(m): m.name for m in enum}


def test_every_status_has_its_exception():
    documented = DOC.codes("### Status codes")
    assert documented.pop(wire.STATUS_OK) == "ok"
    ours = {code: cls.status_name for code, cls in errors.REFUSALS.items()}
    assert ours == documented
    for code, cls in errors.REFUSALS.items():
        assert issubclass(cls, errors.RefusedError) and issubclass(cls, errors.IkdError)
        assert type(errors.refusal(code, "why")) is cls


def test_task_codes_match_the_doc():
    ours = {code: label for code, label in enumerate(wire.TASK_LABELS) if label}
    assert DOC.codes("Task component codes") == ours
    assert wire.TASK_LABELS[0] == ""


def _services() -> dict:
    """The services table as {name with <instance> = "left", <tag> = 16 hex digits of the
    documented listener example's tag: (pattern, created by, payload type names)}."""
    table = next(t for t in DOC.tables if t.header[0] == "service name")
    assert table.header == ["service name", "pattern", "created by", "payloads"], table.header
    tag = re.search(r"`ikd-client-([0-9a-f]{16})`", DOC.text).group(1)
    return {
        r[0].strip("`").replace("<instance>", "left").replace("<tag>", tag): (
            r[1],
            r[2],
            tuple(p.strip().strip("`") for p in r[3].split("→")) if r[3] else (),
        )
        for r in table.rows
    }, int(tag, 16)


def test_service_names_match_the_doc():
    documented, tag = _services()
    step, discovery = wire.EndpointNames.step("left"), wire.EndpointNames.discovery()
    pose = wire.EndpointNames.pose("left")
    boards = wire.BoardNames.of("left", tag)
    assert set(documented) == set(step) | set(pose) | set(discovery) | set(boards)
    for names, request, response in [
        (step, wire.AttachRequest, wire.AttachResponse),
        (pose, wire.PoseRequest, wire.PoseResponse),
        (discovery, wire.DiscoveryRequest, wire.DiscoveryResponse),
    ]:
        pattern, _, payloads = documented[names.rpc]
        assert pattern == "request-response"
        assert payloads == (request.type_name(), response.type_name())
        for event in (names.request_ready, names.response_ready):
            assert documented[event][0] == "event" and documented[event][2] == ()
    assert step.request_ready == discovery.request_ready == "ikd/request-ready"
    assert pose.request_ready == "ikd/pose-request-ready"
    assert pose.rpc == "ikd/left/pose" and pose.response_ready == "ikd/left/pose/response-ready"
    assert step.rpc == "ikd/left/attach" and step.response_ready == "ikd/left/response-ready"
    assert discovery.response_ready == "ikd/discovery/response-ready"
    # The boards are the client's own; everything else the client only opens.
    for board, value in [(boards.request, wire.StepRequest), (boards.reply, wire.StepResponse)]:
        assert documented[board] == ("blackboard", "client", (value.type_name(),))
    created = {name for name, (_, by, _) in documented.items() if by == "client"}
    assert created == set(boards)


def test_remote_keys_match_the_doc():
    """The remote endpoints table, with ``<cell>`` = "cell-a" and ``<instance>`` = "left"."""
    table = DOC.table("## Remote endpoints (Zenoh)")
    assert table.header[:4] == ["key expression", "kind", "request payload", "answer payload"]
    documented = {
        r[0].strip("`").replace("<cell>", "cell-a").replace("<instance>", "left"): (r[2], r[3])
        for r in table.rows
    }
    keys = wire.RemoteKeys.of("cell-a", "left")
    assert documented == {
        keys.liveliness: ("–", "–"),
        keys.step: ("StepRequest", "StepResponse"),
        keys.pose: ("PoseRequest", "PoseResponse"),
        keys.describe: ("none", "RemoteDescription"),
    }
    assert wire.parse_liveliness_key(keys.liveliness) == ("cell-a", "left")
    assert re.search(
        rf"liveliness query on `{re.escape(wire.REMOTE_DISCOVERY_SELECTOR)}`", DOC.text
    )


def test_boards_match_the_doc():
    """Key 0 of key type ``u64``: the wheel names ``ctypes.c_uint64`` so, as Rust names
    ``u64``; and the limits the client sets when it creates a board."""
    text = " ".join(DOC.text.split())  # paragraphs without their line breaks
    key = re.search(
        r"one entry, key `(\d+)` of key type `(\w+)` \(iceoryx2 type name `(\w+)`\)", text
    )
    assert key, "the boards' key is not documented"
    assert int(key.group(1)) == wire.BOARD_KEY
    assert iox.get_type_name(ctypes.c_uint64) == key.group(3)
    assert DOC.limit("readers per board (set by the client)") == wire.BOARD_MAX_READERS
    assert DOC.limit("nodes per board (set by the client)") == wire.BOARD_MAX_NODES


def test_request_ids_match_the_doc_example():
    example = re.search(r"request id of `(ikd/[^`]+/attach)` is (\d+)", DOC.text)
    assert wire.EndpointNames.step(example.group(1).split("/")[1]).request_id == int(
        example.group(2)
    )
    assert wire.EndpointNames.discovery().request_id == 0
    assert wire.fnv1a32(b"foobar") == 0xBF9CF968


def test_listener_name_matches_the_doc_example():
    example = re.search(r"`(ikd-client-([0-9a-f]{16}))`", DOC.text)
    assert wire.listener_name(int(example.group(2), 16)) == example.group(1)


def test_instance_name_rules_match_the_doc():
    longest = int(re.search(r"Instance names are 1 to (\d+) bytes", DOC.text).group(1))
    wire.check_instance_name("a" * longest)
    wire.check_instance_name("Arm_1-left.v2")
    for bad in ["", "a" * (longest + 1), "a/b", "with space", "ü"]:
        with pytest.raises(errors.InputError):
            wire.check_instance_name(bad)
