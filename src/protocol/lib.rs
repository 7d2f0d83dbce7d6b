//! rddlsim's competition protocol, without sockets: typed messages for both
//! directions, their XML encoding byte for byte as rddlsim writes it, a
//! decoder that accepts what rddlsim's peers send, and the NUL-terminated
//! framing. `../shared/design/protocol.md` is the specification.
//!
//! Invariants: `decode_*(encode(m)) == m` for every message (a property
//! test); decoding never panics, on any bytes; the encoder writes numbers as
//! Java's `Double.toString` does, because rddlsim's peers parse them.
//!
//! - [`message`]: the messages of both directions and their XML.
//! - [`xml`]: the XML tree, escaping and Java's number format under them.
//! - [`frame`]: framing (a NUL, or the close of the root element), with a
//!   size limit.
//! - [`mdpsim`]: mdpsim's protocol (IPPC 2004–2008, PPDDL), which the
//!   server also speaks.
//! - [`task`]: the task text of session-init and the fluent and action
//!   names on the wire.
//! - [`connection`]: a blocking TCP connection for clients.

pub mod connection;
pub mod frame;
pub mod mdpsim;
pub mod message;
pub mod task;
pub mod xml;

pub use frame::{Frame, Framer};
pub use message::{ActionValue, ClientMessage, FluentValue, ServerMessage};
pub use xml::{java_double, parse_xml, DecodeError, Element, MAX_DEPTH};

/// The XML declaration rddlsim puts before every message.
pub const XML_DECL: &str = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";

/// Messages over this size are refused (1 MiB, as the server's default).
pub const DEFAULT_MAX_MESSAGE: usize = 1 << 20;

/// Normalises an action or fluent name as rddlsim matches them: case
/// folded, `_` and `-` the same.
pub fn normalize_name(s: &str) -> String {
    s.trim().to_lowercase().replace('_', "-")
}
