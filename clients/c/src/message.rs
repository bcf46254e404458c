//! Error messages kept in fixed buffers: a failing call formats its message in place, without
//! allocating, where the caller reads it back as a NUL-terminated string.

use std::cell::RefCell;
use std::ffi::c_char;
use std::fmt::Write;

/// Capacity of an error message, NUL terminator included (longer messages are cut at a
/// character boundary).
pub const IKD_MESSAGE_CAPACITY: usize = 512;

pub(crate) struct Message {
    text: [u8; IKD_MESSAGE_CAPACITY],
}

/// Writes into a [`Message`] up to its capacity (less the terminator), whole characters only.
struct Cursor<'a> {
    text: &'a mut [u8; IKD_MESSAGE_CAPACITY],
    len: usize,
}

impl Write for Cursor<'_> {
    fn write_str(&mut self, s: &str) -> std::fmt::Result {
        let room = IKD_MESSAGE_CAPACITY - 1 - self.len;
        let mut take = s.len().min(room);
        while !s.is_char_boundary(take) {
            take -= 1;
        }
        self.text[self.len..self.len + take].copy_from_slice(&s.as_bytes()[..take]);
        self.len += take;
        Ok(())
    }
}

impl Message {
    pub const fn new() -> Self {
        Self {
            text: [0; IKD_MESSAGE_CAPACITY],
        }
    }

    /// Replaces the message with `what`.
    pub fn set(&mut self, what: &impl std::fmt::Display) {
        let mut cursor = Cursor {
            text: &mut self.text,
            len: 0,
        };
        // A Display impl that fails leaves what it wrote so far: still a message.
        let _ = write!(cursor, "{what}");
        let len = cursor.len;
        self.text[len] = 0;
    }

    pub fn as_ptr(&self) -> *const c_char {
        self.text.as_ptr().cast()
    }
}

/// An empty NUL-terminated string.
pub(crate) fn empty() -> *const c_char {
    "\0".as_ptr().cast()
}

thread_local! {
    /// The message of the calling thread's last failed call that had no handle to keep it in.
    static LAST: RefCell<Message> = const { RefCell::new(Message::new()) };
}

/// Records `what` as the calling thread's last message.
pub(crate) fn set_thread_message(what: &impl std::fmt::Display) {
    // Only fails while the thread is being torn down, when nobody can read it any more.
    let _ = LAST.try_with(|m| m.borrow_mut().set(what));
}

/// The calling thread's last message; it stays valid until that thread's next failed call
/// without a handle, or its end.
pub(crate) fn thread_message() -> *const c_char {
    LAST.try_with(|m| m.borrow().as_ptr()).unwrap_or(empty())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::ffi::CStr;

    #[test]
    fn long_messages_are_cut_on_a_character_boundary_and_terminated() {
        let mut m = Message::new();
        m.set(&"é".repeat(IKD_MESSAGE_CAPACITY));
        // SAFETY: `set` always terminates the text inside the buffer.
        let text = unsafe { CStr::from_ptr(m.as_ptr()) }.to_str().unwrap();
        assert_eq!(
            text.len(),
            IKD_MESSAGE_CAPACITY - 2,
            "510 bytes: 255 two-byte chars"
        );
        m.set(&"short");
        let text = unsafe { CStr::from_ptr(m.as_ptr()) };
        assert_eq!(text.to_str(), Ok("short"));
    }
}
