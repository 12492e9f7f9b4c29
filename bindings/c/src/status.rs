//! Status codes, their messages, the error detail, and the one place where
//! the library's errors become codes ([`Failure::library`]).

use core::ffi::{CStr, c_char};
use core::fmt::{self, Write};

use hitl_formation::Error;

/// Status of a call: `HITL_OK` (0) or why it failed.
#[allow(non_camel_case_types)]
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum hitl_status {
    /// Success.
    HITL_OK = 0,
    /// A required pointer is null.
    HITL_ERR_NULL = 1,
    /// The caller's storage is shorter than the handle's `_SIZE` constant.
    HITL_ERR_STORAGE_SIZE = 2,
    /// The storage is not aligned to the handle's `_ALIGN` constant, or a pointer is not aligned to its type.
    HITL_ERR_ALIGN = 3,
    /// A count or a length is out of range: agents, edges, followers,
    /// leaders, readings, or a buffer too short.
    HITL_ERR_LENGTH = 4,
    /// A kind field (arm, joint, DH convention, law, rate source, shape)
    /// holds an unknown value.
    HITL_ERR_KIND = 5,
    /// The library refused the sensing graph.
    HITL_ERR_GRAPH = 6,
    /// The library refused the formation (distances, reference).
    HITL_ERR_FORMATION = 7,
    /// A rigidity test failed.
    HITL_ERR_FRAMEWORK = 8,
    /// The library refused the law's gains, filter or leaders, or its input.
    HITL_ERR_LAW = 9,
    /// The library refused an arm (dimensions, DH table, base, limits).
    HITL_ERR_ARM = 10,
    /// The library refused the impedance (gains, limit, period, cutoff).
    HITL_ERR_IMPEDANCE = 11,
    /// The library refused the loop (counts, leaders, periods, stability).
    HITL_ERR_HITL = 12,
    /// The library refused with an error this version does not know.
    HITL_ERR_OTHER = 13,
    /// A panic was caught during construction (a bug: please report it).
    HITL_ERR_PANIC = 14,
}

use hitl_status::*;

/// Every status, in code order.
const ALL: [hitl_status; 15] = [
    HITL_OK,
    HITL_ERR_NULL,
    HITL_ERR_STORAGE_SIZE,
    HITL_ERR_ALIGN,
    HITL_ERR_LENGTH,
    HITL_ERR_KIND,
    HITL_ERR_GRAPH,
    HITL_ERR_FORMATION,
    HITL_ERR_FRAMEWORK,
    HITL_ERR_LAW,
    HITL_ERR_ARM,
    HITL_ERR_IMPEDANCE,
    HITL_ERR_HITL,
    HITL_ERR_OTHER,
    HITL_ERR_PANIC,
];

impl hitl_status {
    /// The status of `code`, if it is one.
    pub fn from_code(code: u32) -> Option<Self> {
        ALL.iter().copied().find(|s| *s as u32 == code)
    }

    /// The message of [`hitl_error_message`](crate::hitl_error_message).
    pub fn message(self) -> &'static CStr {
        match self {
            HITL_OK => c"ok",
            HITL_ERR_NULL => c"a required pointer is null",
            HITL_ERR_STORAGE_SIZE => c"the storage is smaller than the handle's _SIZE",
            HITL_ERR_ALIGN => c"the storage or a pointer is not aligned",
            HITL_ERR_LENGTH => c"a count or length is out of range",
            HITL_ERR_KIND => c"a kind field holds an unknown value",
            HITL_ERR_GRAPH => c"the graph was refused",
            HITL_ERR_FORMATION => c"the formation was refused",
            HITL_ERR_FRAMEWORK => c"the rigidity test failed",
            HITL_ERR_LAW => c"the formation law refused its gains or its input",
            HITL_ERR_ARM => c"an arm was refused",
            HITL_ERR_IMPEDANCE => c"the impedance was refused",
            HITL_ERR_HITL => c"the HITL loop was refused",
            HITL_ERR_OTHER => c"the library refused the configuration",
            HITL_ERR_PANIC => c"a panic was caught (a bug)",
        }
    }
}

/// Bytes of [`hitl_error_detail::message`], its NUL included.
pub const HITL_MESSAGE_LEN: usize = 160;

/// What an init function found wrong, beside its status.
#[allow(non_camel_case_types)]
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct hitl_error_detail {
    /// The status the function returned.
    pub status: hitl_status,
    /// The config field at fault (`"followers[1]"`, `"formation.edge_count"`,
    /// `"law"`), a static string; NULL when the status says it all.
    pub field: *const c_char,
    /// The library's message, NUL-terminated and cut to fit: what is wrong,
    /// with the parameter, its value and its limit
    /// (`"formation law: gain `delta` of edge 1 = 0 must be finite and > 0"`);
    /// empty when the error is this layer's own.
    pub message: [c_char; HITL_MESSAGE_LEN],
}

/// A refusal: its status, the config field, the library's error if any.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Failure {
    pub status: hitl_status,
    pub field: Option<&'static CStr>,
    pub error: Option<Error>,
}

impl Failure {
    /// A refusal of this layer: `status` about `field`.
    pub fn new(status: hitl_status, field: &'static CStr) -> Self {
        Self {
            status,
            field: Some(field),
            error: None,
        }
    }

    /// `status` alone: no field, no library error.
    pub fn bare(status: hitl_status) -> Self {
        Self {
            status,
            field: None,
            error: None,
        }
    }

    /// A required pointer is null.
    pub fn null(field: &'static CStr) -> Self {
        Self::new(HITL_ERR_NULL, field)
    }

    /// The library's error `e` about `field`: the one mapping from the
    /// library's error types to codes, by the top-level [`Error`]'s
    /// variant.
    pub fn library(field: &'static CStr, e: impl Into<Error>) -> Self {
        let error = e.into();
        let status = match error {
            Error::Graph(_) => HITL_ERR_GRAPH,
            Error::Formation(_) => HITL_ERR_FORMATION,
            Error::Framework(_) => HITL_ERR_FRAMEWORK,
            Error::Law(_) => HITL_ERR_LAW,
            Error::Arm(_) => HITL_ERR_ARM,
            Error::Impedance(_) => HITL_ERR_IMPEDANCE,
            Error::Hitl(_) => HITL_ERR_HITL,
            _ => HITL_ERR_OTHER,
        };
        Self {
            status,
            field: Some(field),
            error: Some(error),
        }
    }

    /// The detail of this refusal.
    pub fn detail(&self) -> hitl_error_detail {
        let mut d = hitl_error_detail {
            status: self.status,
            field: self.field.map_or(core::ptr::null(), CStr::as_ptr),
            message: [0; HITL_MESSAGE_LEN],
        };
        if let Some(e) = &self.error {
            let mut w = CBuf {
                buf: &mut d.message,
                len: 0,
            };
            // A full buffer stops the writer; the message is then cut.
            let _ = write!(w, "{e}");
        }
        d
    }
}

/// Writes text into a C buffer, keeping the last byte for the NUL (the
/// buffer starts zeroed) and cutting at a character boundary.
struct CBuf<'a> {
    buf: &'a mut [c_char],
    len: usize,
}

impl Write for CBuf<'_> {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        for ch in s.chars() {
            let mut utf8 = [0u8; 4];
            let bytes = ch.encode_utf8(&mut utf8).as_bytes();
            let end = self.len + bytes.len();
            let room = self.buf.len().saturating_sub(1);
            let Some(dst) = self.buf.get_mut(self.len..end).filter(|_| end <= room) else {
                return Err(fmt::Error);
            };
            for (d, &b) in dst.iter_mut().zip(bytes) {
                *d = b as c_char;
            }
            self.len = end;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hitl_formation::formation::LawError;

    #[test]
    fn codes_round_trip_and_every_message_is_distinct() {
        for (i, s) in ALL.iter().enumerate() {
            assert_eq!(*s as u32, i as u32);
            assert_eq!(hitl_status::from_code(i as u32), Some(*s));
        }
        assert_eq!(hitl_status::from_code(ALL.len() as u32), None);
        for a in ALL {
            for b in ALL {
                assert_eq!(a == b, a.message() == b.message());
            }
        }
    }

    #[test]
    fn library_errors_map_by_origin_and_keep_their_message() {
        let f = Failure::library(c"law", LawError::MissingVelocities);
        assert_eq!(f.status, HITL_ERR_LAW);
        let d = f.detail();
        // SAFETY: `detail` NUL-terminates the message and `field` is static.
        let (msg, field) = unsafe { (CStr::from_ptr(d.message.as_ptr()), CStr::from_ptr(d.field)) };
        let expected = std::format!("{}", Error::from(LawError::MissingVelocities));
        assert_eq!(msg.to_str(), Ok(expected.as_str()));
        assert_eq!(field, c"law");
        assert!(
            Failure::null(c"cfg")
                .detail()
                .message
                .iter()
                .all(|&c| c == 0)
        );
    }

    #[test]
    fn a_long_message_is_cut_at_a_character_and_terminated() {
        let mut buf = [0 as c_char; 8];
        let mut w = CBuf {
            buf: &mut buf,
            len: 0,
        };
        // "abcd" then 'é' (2 bytes) fill 6 of the 7 text bytes; the next
        // 'é' would need 8.
        assert!(write!(w, "abcdéé").is_err());
        assert_eq!(w.len, 6);
        let bytes: std::vec::Vec<u8> = buf[..6].iter().map(|&c| c as u8).collect();
        assert_eq!(core::str::from_utf8(&bytes), Ok("abcdé"));
        assert_eq!(buf[6], 0);
        // Exactly full: seven bytes of text and the NUL.
        let mut buf = [0 as c_char; 8];
        let mut w = CBuf {
            buf: &mut buf,
            len: 0,
        };
        assert!(write!(w, "1234567").is_ok());
        assert!(write!(w, "8").is_err());
        assert_eq!(buf[7], 0);
    }
}
