//! The verdicts several integration tests reach the same way.

use fmi_importer::{ERROR, LogMessage};
use std::fmt::Debug;

/// One case of a state-table test (FMI 2.0 §4.2.4, §3.2.3): `name`
/// called on FMU `id` in `phase` returned `status`; `refused` says whether
/// the FMU logged that the call is not allowed now. An allowed call must
/// not be refused; a forbidden one must return fmi2Error and be refused.
/// `log` gives the instance's messages for the failure's text.
pub fn assert_state_table_case(
    (id, name, phase): (&str, &str, impl Debug),
    allowed: bool,
    status: i32,
    refused: bool,
    log: impl FnOnce() -> Vec<LogMessage>,
) {
    if allowed {
        assert!(!refused, "{id}: {name} in {phase:?} is allowed: {:?}", log());
    } else {
        assert!(
            status == ERROR && refused,
            "{id}: {name} in {phase:?} must be refused: status {status}, {:?}",
            log()
        );
    }
}
