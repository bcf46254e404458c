//! A client's two blackboards (protocol version 2): the request board it writes each step to
//! and the reply board the server answers on. The client creates both, so they live exactly
//! as long as its connection; writing a step and reading its answer allocate nothing.

use crate::ClientError;
use iceoryx2::port::reader::{BlackboardValue, EntryHandle, Reader};
use iceoryx2::port::writer::{EntryHandleMut, Writer};
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::blackboard;
use ikd_wire::{Boards, StepRequest, StepResponse, BOARD_KEY, BOARD_MAX_NODES, BOARD_MAX_READERS};

type Board = blackboard::PortFactory<ipc::Service, u64>;

/// The boards of one connection. Fields are dropped in order: entry handles before their
/// ports, ports before their services.
pub(crate) struct ClientBoards {
    request: EntryHandleMut<ipc::Service, u64, StepRequest>,
    reply: EntryHandle<ipc::Service, u64, StepResponse>,
    _writer: Writer<ipc::Service, u64>,
    _reader: Reader<ipc::Service, u64>,
    _request_board: Board,
    reply_board: Board,
    /// The reply as last read, with its generation: a board whose generation still matches
    /// holds nothing new.
    last_read: Option<BlackboardValue<StepResponse>>,
}

/// Creates a board with its one entry, all zeros.
fn create_board<T: ZeroCopySend + Copy + 'static>(
    node: &Node<ipc::Service>,
    name: &str,
    zero: T,
) -> Result<Board, ClientError> {
    let service = ServiceName::new(name).map_err(|e| ClientError::ipc("naming a board", e))?;
    node.service_builder(&service)
        .blackboard_creator::<u64>()
        .max_readers(BOARD_MAX_READERS)
        .max_nodes(BOARD_MAX_NODES)
        .add::<T>(BOARD_KEY, zero)
        .create()
        .map_err(|e| ClientError::Unusable {
            service: name.to_string(),
            why: format!("creating the board failed: {e:?}"),
        })
}

impl ClientBoards {
    /// Creates the boards of the client with `reply_tag` on `instance` (a valid name).
    pub fn create(
        node: &Node<ipc::Service>,
        instance: &str,
        reply_tag: u64,
    ) -> Result<Self, ClientError> {
        let names = Boards::of(instance, reply_tag);
        let request_board = create_board(node, &names.request, StepRequest::zeroed())?;
        let reply_board = create_board(node, &names.reply, StepResponse::zeroed())?;
        let writer = request_board
            .writer_builder()
            .create()
            .map_err(|e| ClientError::ipc("creating the request board's writer", e))?;
        let request = writer
            .entry::<StepRequest>(&BOARD_KEY)
            .map_err(|e| ClientError::ipc("finding the request entry", e))?;
        let reader = reply_board
            .reader_builder()
            .create()
            .map_err(|e| ClientError::ipc("creating the reply board's reader", e))?;
        let reply = reader
            .entry::<StepResponse>(&BOARD_KEY)
            .map_err(|e| ClientError::ipc("finding the reply entry", e))?;
        Ok(Self {
            request,
            reply,
            _writer: writer,
            _reader: reader,
            _request_board: request_board,
            reply_board,
            last_read: None,
        })
    }

    /// Puts `req` on the request board (replacing whatever was there).
    pub fn write(&self, req: &StepRequest) {
        self.request.update_with_copy(*req);
    }

    /// Whether a server holds the reply board (it does from attaching until it lets go).
    pub fn has_server(&self) -> bool {
        self.reply_board.dynamic_config().number_of_writers() > 0
    }

    /// The reply to the request with `seq`, if it is on the board.
    pub fn reply_to(&mut self, seq: u64) -> Option<StepResponse> {
        if let Some(last) = &self.last_read {
            if self.reply.is_up_to_date(last) {
                return None;
            }
        }
        let read = self.reply.get();
        let reply = *read;
        self.last_read = Some(read);
        (reply.seq == seq).then_some(reply)
    }
}
