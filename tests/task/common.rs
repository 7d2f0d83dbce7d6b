//! Helpers shared by this binary's tests: the workspace's own
//! (`relplan-test-support`) and those only these tests need.

pub use relplan_test_support::*;
