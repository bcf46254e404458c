//! Writing text into the fixed-capacity, NUL-terminated byte fields of the wire types without
//! allocating: error details are formatted straight into the response.

use std::fmt;

/// A `fmt::Write` sink over a byte field. Text that does not fit is cut at a character
/// boundary; one byte is always kept for the terminating NUL.
pub struct FixedText<'a> {
    field: &'a mut [u8],
    len: usize,
}

impl<'a> FixedText<'a> {
    /// Clears `field` (all NULs) and starts writing at its beginning.
    pub fn new(field: &'a mut [u8]) -> Self {
        field.fill(0);
        Self { field, len: 0 }
    }
}

impl fmt::Write for FixedText<'_> {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        let room = self.field.len().saturating_sub(1) - self.len;
        let mut take = s.len().min(room);
        while !s.is_char_boundary(take) {
            take -= 1;
        }
        self.field[self.len..self.len + take].copy_from_slice(&s.as_bytes()[..take]);
        self.len += take;
        Ok(())
    }
}

/// Copies `text` into `field` (NUL-padded, cut to fit).
pub fn write_text(field: &mut [u8], text: &str) {
    use fmt::Write;
    // Writing a &str into FixedText cannot fail.
    let _ = FixedText::new(field).write_str(text);
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::fmt::Write;

    #[test]
    fn text_is_nul_terminated_and_cut_at_char_boundaries() {
        let mut field = [0xffu8; 9];
        write!(FixedText::new(&mut field), "q[{}]={}", 3, 2.5).unwrap();
        assert_eq!(&field, b"q[3]=2.5\0");
        let mut field = [0xffu8; 8];
        write!(FixedText::new(&mut field), "q[{}]={}", 3, 2.5).unwrap();
        assert_eq!(&field, b"q[3]=2.\0");
        let mut field = [0xffu8; 8];
        let sigmas = "σσσσ";
        write!(FixedText::new(&mut field), "ab{sigmas}").unwrap();
        // 7 usable bytes: "ab" + three 2-byte σ = 8 > 7, so two σ fit.
        assert_eq!(&field[..6], "abσσ".as_bytes());
        assert_eq!(&field[6..], &[0, 0]);
    }

    #[test]
    fn write_text_pads_with_nuls() {
        let mut field = [1u8; 6];
        write_text(&mut field, "left");
        assert_eq!(&field, b"left\0\0");
    }
}
