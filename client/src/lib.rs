//! The planner client (filled by the protocol issue).
