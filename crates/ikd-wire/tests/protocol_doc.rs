//! `docs/protocol.md` is the specification foreign clients are written from: every layout
//! table (offsets, sizes, types, field order, type names) and every code table in it must
//! match the Rust definitions, and the layouts must have no implicit padding.

use iceoryx2::prelude::ZeroCopySend;
use ikd_wire::codes::{flags, mode, overrides, status, stop, task, wake};
use ikd_wire::*;
use std::collections::BTreeMap;
use std::mem::{align_of, offset_of, size_of};

/// The spelling of a field type in the doc's tables.
trait DocType {
    fn doc_name() -> String;
}

macro_rules! doc_type {
    ($($t:ty => $name:expr),* $(,)?) => {
        $(impl DocType for $t {
            fn doc_name() -> String {
                $name.to_string()
            }
        })*
    };
}

doc_type!(u8 => "u8", u32 => "u32", u64 => "u64", f64 => "f64", InstanceInfo => "InstanceInfo");

impl<T: DocType, const N: usize> DocType for [T; N] {
    fn doc_name() -> String {
        format!("{}[{N}]", T::doc_name())
    }
}

/// (offset, size, type, name) of one field.
type Field = (usize, usize, String, String);

fn field<T, F: DocType>(_: impl Fn(&T) -> &F, offset: usize, name: &str) -> Field {
    (offset, size_of::<F>(), F::doc_name(), name.to_string())
}

/// The layout of a struct from its definition: every field, in declaration order.
macro_rules! layout {
    ($t:ty { $($f:ident),* $(,)? }) => {
        vec![$(field(|x: &$t| &x.$f, offset_of!($t, $f), stringify!($f))),*]
    };
}

/// A struct as the doc must describe it.
struct Layout {
    type_name: Option<&'static str>,
    size: usize,
    align: usize,
    fields: Vec<Field>,
}

fn layout_of<T>(type_name: Option<&'static str>, fields: Vec<Field>) -> Layout {
    Layout {
        type_name,
        size: size_of::<T>(),
        align: align_of::<T>(),
        fields,
    }
}

fn type_name<T: ZeroCopySend>() -> Option<&'static str> {
    // SAFETY: `type_name` only returns the name given in `#[type_name(...)]`.
    Some(unsafe { <T as ZeroCopySend>::type_name() })
}

fn rust_layouts() -> BTreeMap<&'static str, Layout> {
    BTreeMap::from([
        (
            "StepRequest",
            layout_of::<StepRequest>(
                type_name::<StepRequest>(),
                layout!(StepRequest {
                    version,
                    n_joints,
                    n_rows,
                    mode,
                    seq,
                    reply_tag,
                    wake,
                    overrides,
                    weighted_mask,
                    _pad0,
                    dt,
                    lambda,
                    lambda_max,
                    epsilon,
                    w_min,
                    weights,
                    dx,
                    q,
                    joint_weights,
                    posture,
                    limit_avoidance,
                    posture_gain
                }),
            ),
        ),
        (
            "StepResponse",
            layout_of::<StepResponse>(
                type_name::<StepResponse>(),
                layout!(StepResponse {
                    version,
                    status,
                    seq,
                    solve_ns,
                    instance_seq,
                    n_joints,
                    n_rows,
                    flags,
                    clipped_joints,
                    lambda,
                    sigma_hat,
                    condition_number,
                    velocity_scale,
                    dq,
                    singular_values,
                    weights,
                    achieved_dx,
                    task_error,
                    degenerate_direction,
                    dq_task,
                    dq_null,
                    joint_weights,
                    detail
                }),
            ),
        ),
        (
            "PoseRequest",
            layout_of::<PoseRequest>(
                type_name::<PoseRequest>(),
                layout!(PoseRequest {
                    version,
                    n_joints,
                    seq,
                    reply_tag,
                    wake,
                    max_iterations,
                    max_restarts,
                    _pad0,
                    timeout_ms,
                    tolerance,
                    position,
                    rotation,
                    seed
                }),
            ),
        ),
        (
            "PoseResponse",
            layout_of::<PoseResponse>(
                type_name::<PoseResponse>(),
                layout!(PoseResponse {
                    version,
                    status,
                    seq,
                    solve_ns,
                    n_joints,
                    stop,
                    converged,
                    iterations,
                    restarts,
                    _pad0,
                    position_error,
                    rotation_error,
                    q,
                    detail
                }),
            ),
        ),
        (
            "AttachRequest",
            layout_of::<AttachRequest>(
                type_name::<AttachRequest>(),
                layout!(AttachRequest {
                    version,
                    wake,
                    reply_tag
                }),
            ),
        ),
        (
            "AttachResponse",
            layout_of::<AttachResponse>(
                type_name::<AttachResponse>(),
                layout!(AttachResponse {
                    version,
                    status,
                    reply_tag,
                    detail
                }),
            ),
        ),
        (
            "DiscoveryRequest",
            layout_of::<DiscoveryRequest>(
                type_name::<DiscoveryRequest>(),
                layout!(DiscoveryRequest {
                    version,
                    wake,
                    seq,
                    reply_tag
                }),
            ),
        ),
        (
            "DiscoveryResponse",
            layout_of::<DiscoveryResponse>(
                type_name::<DiscoveryResponse>(),
                layout!(DiscoveryResponse {
                    version,
                    status,
                    seq,
                    server_pid,
                    n_instances,
                    instances
                }),
            ),
        ),
        (
            "InstanceInfo",
            layout_of::<InstanceInfo>(
                None,
                layout!(InstanceInfo {
                    name,
                    profile,
                    n_joints,
                    n_rows,
                    rate_hz,
                    task,
                    _pad0,
                    lower,
                    upper,
                    velocity,
                    joint_names
                }),
            ),
        ),
        (
            "RemoteDescription",
            layout_of::<RemoteDescription>(
                None,
                layout!(RemoteDescription {
                    version,
                    server_pid,
                    info
                }),
            ),
        ),
    ])
}

fn doc() -> String {
    std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../docs/protocol.md"
    ))
    .unwrap()
}

fn cells(line: &str) -> Vec<String> {
    line.trim()
        .trim_matches('|')
        .split('|')
        .map(|c| c.trim().trim_matches('`').to_string())
        .collect()
}

/// The tables of the doc: (header cells, rows of cells, the nearest `###` heading above).
fn tables(doc: &str) -> Vec<(Vec<String>, Vec<Vec<String>>, String)> {
    let mut out = Vec::new();
    let mut heading = String::new();
    let mut lines = doc.lines().peekable();
    while let Some(line) = lines.next() {
        if let Some(h) = line.strip_prefix("### ") {
            heading = h.to_string();
        }
        if line.starts_with('|')
            && lines
                .peek()
                .is_some_and(|l| l.starts_with("|--") || l.starts_with("|:") || l.starts_with("|-"))
        {
            let header = cells(line);
            lines.next();
            let mut rows = Vec::new();
            while let Some(row) = lines.next_if(|l| l.starts_with('|')) {
                rows.push(cells(row));
            }
            out.push((header, rows, heading.clone()));
        }
    }
    out
}

/// `StepRequest (`ikd_step_request_v2`, 312 bytes, alignment 8)` → parts.
fn parse_heading(heading: &str) -> (String, Option<String>, usize, usize) {
    let (name, rest) = heading.split_once(" (").expect("a layout heading");
    let parts: Vec<&str> = rest.trim_end_matches(')').split(", ").collect();
    let number = |p: &str, unit: &str| {
        p.strip_suffix(unit)
            .or(p.strip_prefix(unit))
            .unwrap()
            .trim()
            .parse()
            .unwrap()
    };
    match parts.as_slice() {
        [ty, size, align] => (
            name.to_string(),
            Some(ty.trim_matches('`').to_string()),
            number(size, " bytes"),
            number(align, "alignment "),
        ),
        [size, align] => (
            name.to_string(),
            None,
            number(size, " bytes"),
            number(align, "alignment "),
        ),
        _ => panic!("layout heading {heading:?}"),
    }
}

#[test]
fn the_layout_tables_match_the_rust_types() {
    let doc = doc();
    let mut rust = rust_layouts();
    for (header, rows, heading) in tables(&doc) {
        if header.first().map(String::as_str) != Some("offset") {
            continue;
        }
        let (name, ty, size, align) = parse_heading(&heading);
        let expected = rust
            .remove(name.as_str())
            .unwrap_or_else(|| panic!("doc describes unknown or repeated {name}"));
        assert_eq!(ty.as_deref(), expected.type_name, "{name}: type name");
        assert_eq!(
            (size, align),
            (expected.size, expected.align),
            "{name}: size, alignment"
        );
        let documented: Vec<Field> = rows
            .iter()
            .map(|r| {
                (
                    r[0].parse().unwrap(),
                    r[1].parse().unwrap(),
                    r[2].clone(),
                    r[3].clone(),
                )
            })
            .collect();
        assert_eq!(documented, expected.fields, "{name}: fields");
        // No implicit padding: the fields tile the struct.
        let mut end = 0;
        for (offset, size, _, field) in &expected.fields {
            assert_eq!(
                *offset, end,
                "{name}.{field} is not right after the previous field"
            );
            end += size;
        }
        assert_eq!(end, expected.size, "{name} has trailing padding");
    }
    assert!(
        rust.is_empty(),
        "undocumented types: {:?}",
        rust.keys().collect::<Vec<_>>()
    );
}

#[test]
fn the_code_tables_match_the_constants() {
    let doc = doc();
    let documented: Vec<Vec<(u32, String)>> = tables(&doc)
        .into_iter()
        .filter(|(header, _, _)| header.first().map(String::as_str) == Some("value"))
        .map(|(_, rows, _)| {
            rows.iter()
                .map(|r| (r[0].parse().unwrap(), r[1].clone()))
                .collect()
        })
        .collect();
    let named = |pairs: &[(u32, &str)]| {
        pairs
            .iter()
            .map(|(v, n)| (*v, n.to_string()))
            .collect::<Vec<_>>()
    };
    let expected = [
        named(&[
            (mode::DEFAULT, "DEFAULT"),
            (mode::PINV, "PINV"),
            (mode::DLS, "DLS"),
            (mode::WDLS, "WDLS"),
        ]),
        named(&[
            (overrides::LAMBDA, "LAMBDA"),
            (overrides::LAMBDA_MAX, "LAMBDA_MAX"),
            (overrides::EPSILON, "EPSILON"),
            (overrides::W_MIN, "W_MIN"),
            (overrides::WEIGHTS, "WEIGHTS"),
            (overrides::WEIGHTED, "WEIGHTED"),
            (overrides::JOINT_WEIGHTS, "JOINT_WEIGHTS"),
            (overrides::LIMIT_AVOIDANCE, "LIMIT_AVOIDANCE"),
            (overrides::POSTURE, "POSTURE"),
        ]),
        named(&[
            (wake::NONE, "NONE"),
            (wake::TAGGED, "TAGGED"),
            (wake::BROADCAST, "BROADCAST"),
        ]),
        named(&[
            (flags::IN_REGION, "IN_REGION"),
            (flags::SCALED, "SCALED"),
            (flags::CLIPPED, "CLIPPED"),
        ]),
        named(&status::ALL),
        stop::ALL
            .iter()
            .map(|(v, n)| (*v, n.to_uppercase()))
            .collect(),
        task::LABELS
            .iter()
            .enumerate()
            .skip(1)
            .map(|(v, n)| (v as u32, n.to_string()))
            .collect(),
    ];
    assert_eq!(documented.len(), expected.len(), "{documented:?}");
    for (doc_table, table) in documented.iter().zip(&expected) {
        assert_eq!(doc_table, table);
    }
    let all_bits = overrides::LAMBDA
        | overrides::LAMBDA_MAX
        | overrides::EPSILON
        | overrides::W_MIN
        | overrides::WEIGHTS
        | overrides::WEIGHTED
        | overrides::JOINT_WEIGHTS
        | overrides::LIMIT_AVOIDANCE
        | overrides::POSTURE;
    assert_eq!(overrides::ALL, all_bits);
}

#[test]
fn the_service_names_are_the_documented_ones() {
    let doc = doc();
    let step = Endpoint::step("left").unwrap();
    let pose = Endpoint::pose("left").unwrap();
    let discovery = Endpoint::discovery();
    for name in [
        &step.rpc,
        &step.request_ready,
        &step.response_ready,
        &pose.rpc,
        &pose.request_ready,
        &pose.response_ready,
        &discovery.rpc,
        &discovery.request_ready,
        &discovery.response_ready,
    ] {
        let documented = name.replace("left", "<instance>");
        assert!(
            doc.contains(&format!("`{documented}`")),
            "{documented} is not documented"
        );
    }
    let boards = Boards::of("left", 0x3a2f_0000_0001);
    for name in [&boards.request, &boards.reply] {
        let documented = name
            .replace("left", "<instance>")
            .replace("00003a2f00000001", "<tag>");
        assert!(
            doc.contains(&format!("`{documented}`")),
            "{documented} is not documented"
        );
    }
    assert!(doc.contains(&format!("key `{BOARD_KEY}` of key type `u64`")));
    assert!(doc.contains(&format!(
        "| readers per board (set by the client) | {BOARD_MAX_READERS} |"
    )));
    assert!(doc.contains(&format!(
        "| nodes per board (set by the client) | {BOARD_MAX_NODES} |"
    )));
    let left = format!("the request id of `{}` is {}.", step.rpc, step.request_id);
    assert!(doc.contains(&left), "{left}");
    assert!(doc.contains(&format!(
        "request id of `ikd/discovery` is {DISCOVERY_REQUEST_ID}"
    )));
    assert!(doc.contains(&format!(
        "`fnv1a32(\"foobar\")` = {:#x}",
        fnv1a32(b"foobar")
    )));
    assert!(doc.contains(&format!("% {STEP_REQUEST_IDS}`")));
    for service in [REQUEST_READY_NAME, POSE_REQUEST_READY_NAME] {
        assert!(doc.contains(&format!(
            "| largest event id of `{service}` | {MAX_REQUEST_ID} |"
        )));
    }
    assert!(doc.contains(&format!(
        "with the id\n`1 + fnv1a32(pose) % {STEP_REQUEST_IDS}` of the pose service's name"
    )));
    let listener = String::from_utf8(listener_name(0x3a2f_0000_0001).to_vec()).unwrap();
    assert!(doc.contains(&format!("`{listener}`")), "{listener}");
    assert!(
        doc.contains(&format!("version = {PROTOCOL_VERSION}"))
            || doc.contains(&format!("`version` = {PROTOCOL_VERSION}"))
    );
}
