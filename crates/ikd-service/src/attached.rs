//! One attached client as the server sees it: a reader of the client's request board and the
//! writer of its reply board (protocol version 2, `ikd_wire::Boards`).
//!
//! The control thread opens the boards (this allocates and takes milliseconds, once per
//! client, when it attaches) on a node of the `ipc_threadsafe` service type, whose ports may
//! move between threads, and hands the [`Attached`] to the serving thread; it keeps the
//! [`RequestBoard`] to tell when the client has gone, and drops the [`Attached`] when the
//! serving thread hands it back. Serving a client allocates nothing and takes no lock: a new
//! request is noticed by comparing the board's generation counter (one atomic load), read
//! with one copy, and answered with one copy into the reply board.

use crate::endpoint::{ipc_error, service_name, Control};
use crate::ServeError;
use iceoryx2::port::reader::{BlackboardValue, EntryHandle, Reader};
use iceoryx2::port::writer::{EntryHandleMut, Writer};
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::blackboard;
use ikd_wire::{Boards, StepRequest, StepResponse, BOARD_KEY};

type Board = blackboard::PortFactory<Control, u64>;

/// An attached client, as the serving thread serves it. Fields are dropped in order: entry
/// handles before their ports, ports before their services.
pub struct Attached {
    reply_tag: u64,
    request: EntryHandle<Control, u64, StepRequest>,
    reply: EntryHandleMut<Control, u64, StepResponse>,
    _reader: Reader<Control, u64>,
    _writer: Writer<Control, u64>,
    _reply_board: Board,
    /// The request as last read, with the generation it was read at: a board whose
    /// generation still matches holds nothing new.
    last_read: Option<BlackboardValue<StepRequest>>,
    /// The `seq` of the last request answered (0: none; clients start at 1), so that a
    /// request read twice (the generation check may report a change that was already read)
    /// is answered once.
    answered_seq: u64,
}

/// Errors name the board by its role (`label`), not its full name: they go back to the
/// client in a 96-byte detail, and the client knows its boards' names.
fn open_board(node: &Node<Control>, name: &str, label: &str) -> Result<Board, ServeError> {
    node.service_builder(&service_name(name)?)
        .blackboard_opener::<u64>()
        .open()
        .map_err(|e| ipc_error("opening", label, e))
}

const REQUEST: &str = "the request board";
const REPLY: &str = "the reply board";

impl Attached {
    /// Opens the boards of the client with `reply_tag` on `instance`: a reader of its request
    /// board, the writer of its reply board. Fails if either is missing, is of another type,
    /// or already has its writer (another server's).
    pub fn open(
        node: &Node<Control>,
        instance: &str,
        reply_tag: u64,
    ) -> Result<(Self, RequestBoard), ServeError> {
        let names = Boards::of(instance, reply_tag);
        let request_board = open_board(node, &names.request, REQUEST)?;
        let reply_board = open_board(node, &names.reply, REPLY)?;
        let reader = request_board
            .reader_builder()
            .create()
            .map_err(|e| ipc_error("creating a reader", REQUEST, e))?;
        let request = reader
            .entry::<StepRequest>(&BOARD_KEY)
            .map_err(|e| ipc_error("finding entry 0 (StepRequest)", REQUEST, e))?;
        let writer = reply_board
            .writer_builder()
            .create()
            .map_err(|e| ipc_error("creating the writer", REPLY, e))?;
        let reply = writer
            .entry::<StepResponse>(&BOARD_KEY)
            .map_err(|e| ipc_error("finding entry 0 (StepResponse)", REPLY, e))?;
        let client = Self {
            reply_tag,
            request,
            reply,
            _reader: reader,
            _writer: writer,
            _reply_board: reply_board,
            last_read: None,
            answered_seq: 0,
        };
        Ok((client, RequestBoard(request_board)))
    }

    pub fn reply_tag(&self) -> u64 {
        self.reply_tag
    }

    /// The request on the board if it is one not answered yet; it then counts as answered
    /// (answer it with [`Attached::reply`]).
    pub fn new_request(&mut self) -> Option<StepRequest> {
        if let Some(last) = &self.last_read {
            if self.request.is_up_to_date(last) {
                return None;
            }
        }
        let read = self.request.get();
        let request = *read;
        self.last_read = Some(read);
        // Each seq is answered once, and only a seq beyond the last answered one: a request
        // rewritten with an old seq (or seq 0) is not a new step.
        if request.seq <= self.answered_seq {
            return None;
        }
        self.answered_seq = request.seq;
        Some(request)
    }

    /// Writes the answer to the request [`Attached::new_request`] returned.
    pub fn reply(&self, response: &StepResponse) {
        self.reply.update_with_copy(*response);
    }
}

/// An attached client's request board, kept by the control thread to tell when the client has
/// gone. (The ports of the [`Attached`] keep the service alive on their own.)
pub struct RequestBoard(Board);

impl RequestBoard {
    /// The client let go of its request board (it disconnected, or died and dead-node
    /// cleanup removed its ports): nothing will come from it any more. Lock-free.
    pub fn is_abandoned(&self) -> bool {
        self.0.dynamic_config().number_of_writers() == 0
    }
}
