//! The instance's logger: the importer's callback of either API, the
//! categories it has switched on, and the instance name it logs under.

use super::*;
use std::ffi::CString;

pub use fmu_schema::api::LOG_CATEGORIES;

/// Where log messages go: the importer's FMI 2.0 or FMI 3.0 callback.
#[derive(Clone, Copy)]
enum Sink {
    /// fmi2CallbackLogger (variadic, with the instance name).
    Fmi2(fmi2CallbackLogger),
    /// fmi3LogMessageCallback; messages are put in FMI 3.0 words, and
    /// `fmi2Instantiate` is this instantiate function.
    Fmi3(crate::fmi3::fmi3LogMessageCallback),
}

/// The importer's logger callback and its environment.
pub struct Logger {
    sink: Sink,
    env: fmi2ComponentEnvironment,
    name: CString,
    enabled: [bool; LOG_CATEGORIES.len()],
}

// The environment pointer is the importer's; it is only handed back to the
// importer's own callback, from whatever thread the importer calls us on.
unsafe impl Send for Logger {}

impl Logger {
    /// Wraps the importer's FMI 2.0 callback (which may be absent).
    pub fn new(callback: fmi2CallbackLogger, env: fmi2ComponentEnvironment, name: &str, on: bool) -> Self {
        Self::with_sink(Sink::Fmi2(callback), env, name, on)
    }

    /// Wraps the importer's FMI 3.0 callback (which may be absent).
    pub fn new3(
        callback: crate::fmi3::fmi3LogMessageCallback,
        env: fmi2ComponentEnvironment,
        name: &str,
        on: bool,
    ) -> Self {
        Self::with_sink(Sink::Fmi3(callback), env, name, on)
    }

    fn with_sink(sink: Sink, env: fmi2ComponentEnvironment, name: &str, on: bool) -> Self {
        Logger {
            sink,
            env,
            name: CString::new(name.replace('\0', " ")).unwrap_or_default(),
            enabled: [on; LOG_CATEGORIES.len()],
        }
    }

    /// The same callback, environment and name, with every category `on`.
    pub fn all_on(&self) -> Self {
        Logger {
            sink: self.sink,
            env: self.env,
            name: self.name.clone(),
            enabled: [true; LOG_CATEGORIES.len()],
        }
    }

    /// Enables or disables categories (all of them if `categories` is empty).
    pub fn set(&mut self, function: &str, on: bool, categories: &[String]) -> Result<(), FmiError> {
        if categories.is_empty() {
            self.enabled = [on; LOG_CATEGORIES.len()];
            return Ok(());
        }
        for c in categories {
            let Some(k) = LOG_CATEGORIES.iter().position(|(n, _)| n == c) else {
                return Err(FmiError::error(format!(
                    "{function}: unknown log category \"{c}\"; declared: {}",
                    LOG_CATEGORIES.map(|c| c.0).join(", ")
                )));
            };
            self.enabled[k] = on;
        }
        Ok(())
    }

    /// Sends a message: errors and fatals always (they say why a call
    /// failed), other categories when enabled.
    pub fn log(&self, status: fmi2Status, category: &str, message: &str) {
        let k = LOG_CATEGORIES.iter().position(|(n, _)| *n == category).unwrap_or(0);
        let all = self.enabled[LOG_CATEGORIES.len() - 1];
        if !(status >= fmi2Status::Error || self.enabled[k] || all) {
            return;
        }
        let cat = CString::new(category).unwrap_or_default();
        match self.sink {
            Sink::Fmi2(Some(cb)) => {
                let msg = CString::new(message.replace('\0', " ")).unwrap_or_default();
                // SAFETY: the importer gave us this callback for this
                // purpose; every string is NUL-terminated and outlives the
                // call; the format is "%s" with exactly one string argument.
                unsafe {
                    cb(
                        self.env,
                        self.name.as_ptr(),
                        status as i32,
                        cat.as_ptr(),
                        c"%s".as_ptr(),
                        msg.as_ptr(),
                    );
                }
            }
            Sink::Fmi3(Some(cb)) => {
                let msg = CString::new(message.replace('\0', " ")).unwrap_or_default();
                // SAFETY: as above; FMI 3.0's callback takes the message as is.
                unsafe { cb(self.env, status as i32, cat.as_ptr(), msg.as_ptr()) }
            }
            _ => {}
        }
    }
}
