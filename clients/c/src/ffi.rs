//! The exported functions. Each one checks its pointers, runs inside `catch_unwind`, and turns
//! every failure into an [`ikd_error`] with a message: kept in the handle for calls on a
//! handle (which only its own thread uses, so reading it back needs no lock), in the calling
//! thread for the calls that have no handle (connect, listing instances, a NULL handle, a
//! handle of another thread).
//!
//! A handle belongs to the thread that connected it: the Rust client's iceoryx2 ports are
//! single-threaded (reference-counted without atomics), so a call from another thread is
//! refused rather than let race.

use crate::codes::{IKD_WAIT_EVENT, IKD_WAIT_HYBRID, IKD_WAIT_SPIN};
use crate::error::ikd_error::{self, *};
use crate::error::{Failure, Panic};
use crate::message::{empty, set_thread_message, thread_message, Message};
use client::{Client, ClientOptions, WaitStrategy};
use ikd_wire::{InstanceInfo, PoseRequest, PoseResponse, StepRequest, StepResponse};
use std::ffi::{c_char, CStr};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;
use std::time::Duration;

/// A connection to one served instance (opaque). Created by `ikd_client_connect`, freed by
/// `ikd_client_destroy`. It survives its server: after a timeout or a lost server the next
/// call attaches afresh, so the same handle resumes once a server serves the instance again.
pub struct ikd_client {
    client: Client,
    message: Message,
    /// The connecting thread ([`this_thread`]).
    thread: usize,
}

thread_local! {
    /// A thread's identity is the address of its copy of this (distinct among live threads;
    /// reading it is one instruction, cheap enough for every step).
    static MARK: u8 = const { 0 };
}

fn this_thread() -> usize {
    MARK.with(|mark| std::ptr::from_ref(mark) as usize)
}

/// How a client connects and waits. Fill it with `ikd_options_default`, then change fields.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct ikd_options {
    /// Path of the iceoryx2 config file selecting the server's namespace (NUL-terminated,
    /// UTF-8); NULL: the file `$IKD_ICEORYX_CONFIG` names, else iceoryx2's own lookup.
    pub iceoryx_config: *const c_char,
    /// Longest wait for an answer, in µs (> 0): a dead server is reported after it.
    pub timeout_us: u64,
    /// `IKD_WAIT_HYBRID`, `IKD_WAIT_SPIN` or `IKD_WAIT_EVENT`.
    pub wait: u32,
    /// With `IKD_WAIT_HYBRID`: how long to poll before sleeping, in µs.
    pub spin_us: u32,
}

/// Runs `body` with panics caught; a failure's message goes to `record`.
fn guarded(
    record: impl FnOnce(&dyn std::fmt::Display),
    body: impl FnOnce() -> Result<(), Failure>,
) -> ikd_error {
    match catch_unwind(AssertUnwindSafe(body)) {
        Ok(Ok(())) => IKD_OK,
        Ok(Err(failure)) => {
            record(&failure);
            failure.code()
        }
        Err(panic) => {
            record(&Panic(panic));
            IKD_ERR_PANIC
        }
    }
}

/// [`guarded`] for a call without a handle: the message goes to the calling thread.
fn without_handle(body: impl FnOnce() -> Result<(), Failure>) -> ikd_error {
    guarded(|m| set_thread_message(&m), body)
}

/// [`guarded`] for a call on `handle`: the message goes to the handle (to the thread when
/// the handle is NULL or another thread's).
///
/// # Safety
/// `handle` is NULL or a live handle.
unsafe fn on_handle(
    handle: *mut ikd_client,
    body: impl FnOnce(&mut Client) -> Result<(), Failure>,
) -> ikd_error {
    // SAFETY: the caller's promise.
    match unsafe { handle.as_mut() } {
        None => without_handle(|| Err(Failure::Null("the client handle"))),
        Some(handle) if handle.thread != this_thread() => {
            without_handle(|| Err(Failure::WrongThread))
        }
        Some(handle) => {
            let ikd_client {
                client, message, ..
            } = handle;
            guarded(|m| message.set(&m), || body(client))
        }
    }
}

/// `ptr` as a shared reference, if it is non-NULL and aligned.
///
/// # Safety
/// A non-NULL, aligned `ptr` points to a valid `T` for the reference's lifetime.
unsafe fn input<'a, T>(ptr: *const T, what: &'static str) -> Result<&'a T, Failure> {
    if !ptr.is_aligned() {
        return Err(Failure::Null(what));
    }
    // SAFETY: the caller's promise.
    unsafe { ptr.as_ref() }.ok_or(Failure::Null(what))
}

/// `ptr` as a place to write a `T` to, if it is non-NULL and aligned.
fn output<T>(ptr: *mut T, what: &'static str) -> Result<*mut T, Failure> {
    if ptr.is_null() || !ptr.is_aligned() {
        return Err(Failure::Null(what));
    }
    Ok(ptr)
}

/// `n` values at `ptr` (NULL allowed when `n` is 0).
///
/// # Safety
/// A non-NULL `ptr` points to `n` readable, initialised values.
unsafe fn values<'a>(ptr: *const f64, n: usize, what: &'static str) -> Result<&'a [f64], Failure> {
    if n == 0 {
        return Ok(&[]);
    }
    if ptr.is_null() || !ptr.is_aligned() {
        return Err(Failure::Null(what));
    }
    // SAFETY: the caller's promise; the wire capacities are checked by the callers.
    Ok(unsafe { std::slice::from_raw_parts(ptr, n) })
}

/// A NUL-terminated UTF-8 string.
///
/// # Safety
/// A non-NULL `ptr` points to a NUL-terminated string.
unsafe fn text<'a>(ptr: *const c_char, what: &'static str) -> Result<&'a str, Failure> {
    if ptr.is_null() {
        return Err(Failure::Null(what));
    }
    // SAFETY: the caller's promise.
    unsafe { CStr::from_ptr(ptr) }
        .to_str()
        .map_err(|_| Failure::Argument("a string argument is not UTF-8"))
}

/// The Rust client's options for `options` (NULL: the defaults).
///
/// # Safety
/// A non-NULL `options` points to a valid `ikd_options` whose `iceoryx_config` is NULL or a
/// NUL-terminated string.
unsafe fn client_options(options: *const ikd_options) -> Result<ClientOptions, Failure> {
    let options = if options.is_null() {
        default_options()
    } else {
        // SAFETY: the caller's promise.
        *unsafe { input(options, "options") }?
    };
    if options.timeout_us == 0 {
        return Err(Failure::Argument("timeout_us must be greater than 0"));
    }
    let wait = match options.wait {
        IKD_WAIT_HYBRID => WaitStrategy::Hybrid {
            spin: Duration::from_micros(options.spin_us.into()),
        },
        IKD_WAIT_SPIN => WaitStrategy::Spin,
        IKD_WAIT_EVENT => WaitStrategy::Event,
        _ => return Err(Failure::Argument("wait is not one of the IKD_WAIT_ codes")),
    };
    let config_file = match options.iceoryx_config.is_null() {
        true => None,
        // SAFETY: the caller's promise.
        false => Some(Path::new(unsafe {
            text(options.iceoryx_config, "iceoryx_config")
        }?)),
    };
    Ok(ClientOptions {
        timeout: Duration::from_micros(options.timeout_us),
        wait,
        iceoryx: client::iceoryx_config(config_file).map_err(Failure::Config)?,
    })
}

fn default_options() -> ikd_options {
    let defaults = ClientOptions::default();
    let spin = match defaults.wait {
        WaitStrategy::Hybrid { spin } => spin,
        WaitStrategy::Spin | WaitStrategy::Event => Duration::ZERO,
    };
    ikd_options {
        iceoryx_config: std::ptr::null(),
        timeout_us: defaults.timeout.as_micros() as u64,
        wait: IKD_WAIT_HYBRID,
        spin_us: spin.as_micros() as u32,
    }
}

/// Fills `options` with the defaults: no config file (`$IKD_ICEORYX_CONFIG` or iceoryx2's
/// lookup), a 500 ms timeout, hybrid waiting with a 20 µs spin.
///
/// Thread-safe. A NULL `options` is ignored.
///
/// # Safety
/// `options` is NULL or points to writable memory for an `ikd_options`.
#[no_mangle]
pub unsafe extern "C" fn ikd_options_default(options: *mut ikd_options) {
    if let Ok(out) = output(options, "options") {
        // SAFETY: checked non-NULL and aligned; the caller's promise for the rest.
        unsafe { out.write(default_options()) };
    }
}

/// Connects to `instance` (attaching to its server) and stores the new handle in `*out`
/// (NULL on failure). `options` NULL means the defaults. Fails at once when no server serves
/// the instance (`IKD_ERR_NO_SERVER`), after the timeout (at least 1 s) when it does not
/// answer. Allocates (the handle, iceoryx2's ports).
///
/// Thread-safe; the message of a failure is the calling thread's `ikd_last_error_message`.
///
/// # Safety
/// `instance` is NULL or a NUL-terminated string; `options` is NULL or a valid
/// `ikd_options`; `out` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn ikd_client_connect(
    instance: *const c_char,
    options: *const ikd_options,
    out: *mut *mut ikd_client,
) -> ikd_error {
    without_handle(|| {
        let out = output(out, "out")?;
        // SAFETY: checked non-NULL and aligned.
        unsafe { out.write(std::ptr::null_mut()) };
        // SAFETY: the caller's promises.
        let (instance, options) =
            unsafe { (text(instance, "instance")?, client_options(options)?) };
        let client = Client::connect(instance, options)?;
        let handle = Box::new(ikd_client {
            client,
            message: Message::new(),
            thread: this_thread(),
        });
        // SAFETY: as above.
        unsafe { out.write(Box::into_raw(handle)) };
        Ok(())
    })
}

/// Disconnects and frees `client` (NULL is ignored). The server lets go of the connection at
/// its next cleanup. From another thread than the handle's it frees nothing (the message,
/// `IKD_ERR_WRONG_THREAD`'s, goes to `ikd_last_error_message`).
///
/// The handle's thread only; no call on the handle may follow.
///
/// # Safety
/// `client` is NULL or a handle from `ikd_client_connect`, not destroyed yet.
#[no_mangle]
pub unsafe extern "C" fn ikd_client_destroy(client: *mut ikd_client) {
    if client.is_null() {
        return;
    }
    // A panic while dropping iceoryx2's ports must not unwind into C; what is left of the
    // handle is then leaked.
    let _ = without_handle(|| {
        // SAFETY: the caller's promise: a live handle from `Box::into_raw`.
        if unsafe { (*client).thread } != this_thread() {
            return Err(Failure::WrongThread);
        }
        // SAFETY: as above.
        drop(unsafe { Box::from_raw(client) });
        Ok(())
    });
}

/// The message of the last failed call on `client` (`""` if none failed, or for NULL). It
/// stays valid until the next call on the handle fails, or the handle is destroyed.
///
/// The handle's thread (another thread reads a message that thread may be rewriting).
///
/// # Safety
/// `client` is NULL or a live handle.
#[no_mangle]
pub unsafe extern "C" fn ikd_client_error_message(client: *const ikd_client) -> *const c_char {
    // SAFETY: the caller's promise.
    match unsafe { client.as_ref() } {
        Some(handle) => handle.message.as_ptr(),
        None => empty(),
    }
}

/// The message of the calling thread's last failed call that had no handle to keep it
/// (`ikd_client_connect`, `ikd_list_instances`, a call given a NULL handle, the
/// `…_init` helpers). Valid until that thread's next such failure.
///
/// Thread-safe (each thread has its own).
#[no_mangle]
pub extern "C" fn ikd_last_error_message() -> *const c_char {
    thread_message()
}

/// The name of an error code (`"wrong_joint_count"`, `"timeout"`, …; `"unknown"` for any
/// other number): a static string.
///
/// Thread-safe.
#[no_mangle]
pub extern "C" fn ikd_error_name(code: i32) -> *const c_char {
    catch_unwind(|| ikd_error::name(code)).unwrap_or("unknown\0".as_ptr().cast())
}

/// The label of a task component code (`ikd_instance_info::task`, e.g. `"ang y tool"`), a
/// static string; NULL for 0 (an unused row) or a code this version does not define.
///
/// Thread-safe.
#[no_mangle]
pub extern "C" fn ikd_task_label(code: u8) -> *const c_char {
    use std::ffi::CString;
    use std::sync::OnceLock;
    // Built once from the wire's labels, so that the two cannot differ.
    static LABELS: OnceLock<Vec<CString>> = OnceLock::new();
    let labels = catch_unwind(|| {
        LABELS.get_or_init(|| {
            ikd_wire::codes::task::LABELS
                .iter()
                .map(|l| CString::new(*l).expect("labels have no NUL"))
                .collect()
        })
    });
    match labels {
        Ok(labels) if code != 0 => labels
            .get(usize::from(code))
            .map_or(std::ptr::null(), |l| l.as_ptr()),
        _ => std::ptr::null(),
    }
}

/// Fills `request` for one step from `q` (`n_joints` entries) and `dx` (`n_rows` entries),
/// every other setting at the instance's defaults (no override bits, mode 0, dt 0 = the
/// profile's period). Set override fields and bits afterwards. `IKD_ERR_TOO_LARGE` beyond
/// 16 joints or 6 rows; the values themselves are checked by the server.
///
/// Thread-safe; no allocation. Messages go to `ikd_last_error_message`.
///
/// # Safety
/// `request` is NULL or writable; `q` and `dx` are NULL or point to `n_joints` and `n_rows`
/// doubles.
#[no_mangle]
pub unsafe extern "C" fn ikd_step_request_init(
    request: *mut StepRequest,
    q: *const f64,
    n_joints: usize,
    dx: *const f64,
    n_rows: usize,
) -> ikd_error {
    without_handle(|| {
        let out = output(request, "request")?;
        // SAFETY: the caller's promises.
        let (q, dx) = unsafe { (values(q, n_joints, "q")?, values(dx, n_rows, "dx")?) };
        let filled = client::step_request(q, dx)?;
        // SAFETY: checked non-NULL and aligned.
        unsafe { out.write(filled) };
        Ok(())
    })
}

/// One step: sends `request` and writes the server's full step report into `*response`
/// (untouched on failure). The client sets `version`, `seq`, `wake` and `reply_tag`. A refusal
/// returns its wire status (e.g. `IKD_ERR_WRONG_JOINT_COUNT`, `IKD_ERR_NON_FINITE`) with the
/// server's reason as message; `IKD_ERR_TIMEOUT` or `IKD_ERR_NO_SERVER` when the server is gone,
/// after which the next call reconnects.
///
/// No allocation and no lock when it succeeds (a failure formats its message in the handle).
/// The handle's thread only (another thread gets `IKD_ERR_WRONG_THREAD`): connect in the
/// thread that steps, one handle per control thread.
///
/// # Safety
/// `client` is NULL or a live handle; `request` is NULL or a valid `ikd_step_request`;
/// `response` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn ikd_client_step(
    client: *mut ikd_client,
    request: *const StepRequest,
    response: *mut StepResponse,
) -> ikd_error {
    // SAFETY: the caller's promises.
    unsafe {
        on_handle(client, |client| {
            let (request, out) = (input(request, "request")?, output(response, "response")?);
            let answer = client.step(request)?;
            out.write(answer);
            Ok(())
        })
    }
}

/// Fills `request` for a pose solve: the tip at `position` (3 doubles, m, base frame) with
/// `rotation` (9 doubles, the rotation matrix base ← tip, row-major), starting from `seed`
/// (`n_seed` joint positions; NULL and 0: the middle of the joint ranges), with the default
/// tolerance (1e-5), time budget (5 ms), restarts and iterations; change the fields for others.
///
/// Thread-safe; no allocation. Messages go to `ikd_last_error_message`.
///
/// # Safety
/// `request` is NULL or writable; `position` and `rotation` are NULL or point to 3 and 9
/// doubles; `seed` is NULL or points to `n_seed` doubles.
#[no_mangle]
pub unsafe extern "C" fn ikd_pose_request_init(
    request: *mut PoseRequest,
    position: *const f64,
    rotation: *const f64,
    seed: *const f64,
    n_seed: usize,
) -> ikd_error {
    without_handle(|| {
        let out = output(request, "request")?;
        // SAFETY: the caller's promises.
        let (position, rotation, seed) = unsafe {
            (
                values(position, 3, "position")?,
                values(rotation, 9, "rotation")?,
                values(seed, n_seed, "seed")?,
            )
        };
        let position = [position[0], position[1], position[2]];
        let rows =
            std::array::from_fn(|i| [rotation[3 * i], rotation[3 * i + 1], rotation[3 * i + 2]]);
        let seed = (n_seed > 0).then_some(seed);
        let filled = client::pose_request(position, rows, seed)?;
        // SAFETY: checked non-NULL and aligned.
        unsafe { out.write(filled) };
        Ok(())
    })
}

/// Solves for joint positions that bring the tip to the pose `request` asks for, on the
/// server's pose workers (milliseconds), and writes the answer into `*response`, converged or
/// not (its `stop` and `converged` say). `IKD_ERR_BUSY` when the server's pose queue is full.
/// Waits the options' timeout beyond the request's time budget. The first call opens the pose
/// service (allocating); iceoryx2's request-response allocates on every call.
///
/// The handle's thread only (as `ikd_client_step`).
///
/// # Safety
/// As `ikd_client_step`, with an `ikd_pose_request` and an `ikd_pose_response`.
#[no_mangle]
pub unsafe extern "C" fn ikd_client_ik(
    client: *mut ikd_client,
    request: *const PoseRequest,
    response: *mut PoseResponse,
) -> ikd_error {
    // SAFETY: the caller's promises.
    unsafe {
        on_handle(client, |client| {
            let (request, out) = (input(request, "request")?, output(response, "response")?);
            let answer = client.ik(request)?;
            out.write(answer);
            Ok(())
        })
    }
}

/// Describes the handle's instance as its server serves it (through discovery): profile name,
/// joint count and ranges, task size and components, control rate. A setup call: it waits for
/// the server's answer and allocates.
///
/// The handle's thread only (as `ikd_client_step`).
///
/// # Safety
/// `client` is NULL or a live handle; `info` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn ikd_client_describe(
    client: *mut ikd_client,
    info: *mut InstanceInfo,
) -> ikd_error {
    // SAFETY: the caller's promises.
    unsafe {
        on_handle(client, |client| {
            let out = output(info, "info")?;
            let description = client.describe()?;
            out.write(description.info);
            Ok(())
        })
    }
}

/// Lists the instances of every running server of the options' namespace, sorted by name:
/// writes the first `capacity` into `out` and their total number into `*count` (so a
/// `count` beyond `capacity` means `out` was too small). Waits up to the timeout for the
/// servers' answers; allocates.
///
/// Thread-safe; messages go to `ikd_last_error_message`.
///
/// # Safety
/// `options` is NULL or valid; `out` is NULL (with `capacity` 0) or points to `capacity`
/// writable entries; `count` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn ikd_list_instances(
    options: *const ikd_options,
    out: *mut InstanceInfo,
    capacity: usize,
    count: *mut usize,
) -> ikd_error {
    without_handle(|| {
        let count = output(count, "count")?;
        if capacity > 0 {
            output(out, "out")?;
        }
        // SAFETY: the caller's promise.
        let options = unsafe { client_options(options) }?;
        let found = client::list_instances(&options)?;
        for (i, description) in found.iter().take(capacity).enumerate() {
            // SAFETY: `out` holds `capacity` entries (the caller's promise), checked non-NULL
            // and aligned.
            unsafe { out.add(i).write(description.info) };
        }
        // SAFETY: checked non-NULL and aligned.
        unsafe { count.write(found.len()) };
        Ok(())
    })
}
