//! Why a control set or configuration is refused.

use thiserror::Error;

/// A control input that cannot work; each message names the value and what to change.
#[derive(Debug, Error, PartialEq)]
pub enum ControlError {
    #[error("control keys: {0}")]
    Keys(String),
    #[error("control timing: {0}")]
    Timing(String),
    #[error("control set `{set}`: {what}")]
    Set { set: String, what: String },
    #[error("control configuration: {0}")]
    Config(String),
}
