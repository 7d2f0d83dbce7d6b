//! The competition server (filled by the protocol issue).
