//! Logging through the importer's `fmi2CallbackLogger` only.
//!
//! Messages are formatted in Rust and passed as the message string with no variadic
//! arguments; `%` is escaped as `%%` because importers run the message through printf.

#![allow(non_upper_case_globals)]

use super::types::*;
use std::ffi::CString;

/// Log categories declared in `<LogCategories>`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Category {
    /// State changes and other informative messages.
    Events = 0,
    StatusWarning = 1,
    StatusDiscard = 2,
    StatusError = 3,
    StatusFatal = 4,
}

/// (name, description), indexed by `Category as usize`; `logAll` switches all of them.
pub const CATEGORIES: [(&str, &str); 5] = [
    ("logEvents", "State changes and informative messages"),
    ("logStatusWarning", "Messages with status fmi2Warning"),
    (
        "logStatusDiscard",
        "Messages with status fmi2Discard (a step that could not be completed)",
    ),
    (
        "logStatusError",
        "Messages with status fmi2Error (invalid arguments, illegal call sequence)",
    ),
    (
        "logStatusFatal",
        "Messages with status fmi2Fatal (internal errors)",
    ),
];
pub const LOG_ALL: (&str, &str) = ("logAll", "All of the above");

impl Category {
    pub fn for_status(status: fmi2Status) -> Category {
        match status {
            fmi2Warning => Category::StatusWarning,
            fmi2Discard => Category::StatusDiscard,
            fmi2Error => Category::StatusError,
            fmi2Fatal => Category::StatusFatal,
            _ => Category::Events,
        }
    }
}

/// Escapes `%` for the printf-style logger.
pub fn escape_percent(text: &str) -> String {
    text.replace('%', "%%")
}

/// A C string without interior NULs.
pub fn c_string(text: &str) -> CString {
    CString::new(text.replace('\0', " ")).unwrap_or_default()
}

/// The importer's logger plus this instance's category switches, as FMI 2.0 defines
/// them (section 2.1.5): the logger "should only be called for log categories that were
/// enabled by a call to fmi2SetDebugLogging or via loggingOn = fmi2True in
/// fmi2Instantiate".
///
/// - `loggingOn` at instantiation switches every category, the status ones included:
///   with `fmi2False` nothing is logged, as after `fmi2SetDebugLogging(fmi2False, 0, …)`.
/// - `fmi2SetDebugLogging(fmi2True, n > 0, names)` logs only the named categories (the
///   standard: "only debug messages according to the categories argument").
/// - `fmi2SetDebugLogging(fmi2False, n > 0, names)` switches the named ones off and
///   leaves the others as they were.
/// - `n = 0`, or `logAll` among the names, applies `loggingOn` to every category.
///
/// A refused `fmi2Instantiate` is logged whatever `loggingOn` says (`api.rs`): there is
/// no instance whose logging the importer could switch on to learn why.
pub struct Logger {
    callback: fmi2CallbackLogger,
    environment: fmi2ComponentEnvironment,
    instance_name: CString,
    enabled: [bool; CATEGORIES.len()],
}

impl Logger {
    pub fn new(
        callback: fmi2CallbackLogger,
        environment: fmi2ComponentEnvironment,
        instance_name: &str,
        logging_on: bool,
    ) -> Self {
        Logger {
            callback,
            environment,
            instance_name: c_string(instance_name),
            enabled: [logging_on; CATEGORIES.len()],
        }
    }

    pub fn enabled(&self, category: Category) -> bool {
        self.enabled[category as usize]
    }

    /// Sends one message (if its category is on).
    pub fn log(&self, status: fmi2Status, category: Category, message: &str) {
        if !self.enabled(category) {
            return;
        }
        // SAFETY: callback and environment came from the importer at instantiation.
        unsafe {
            send(
                self.callback,
                self.environment,
                &self.instance_name,
                status,
                CATEGORIES[category as usize].0,
                message,
            );
        }
    }

    /// Applies `fmi2SetDebugLogging`; unknown names are refused and nothing changes.
    pub fn set_debug_logging(&mut self, on: bool, names: &[&str]) -> Result<(), String> {
        let mut named = [false; CATEGORIES.len()];
        let mut all = names.is_empty();
        for name in names {
            if *name == LOG_ALL.0 {
                all = true;
                continue;
            }
            match CATEGORIES.iter().position(|(n, _)| n == name) {
                Some(i) => named[i] = true,
                None => {
                    let known: Vec<&str> = CATEGORIES
                        .iter()
                        .map(|(n, _)| *n)
                        .chain([LOG_ALL.0])
                        .collect();
                    return Err(format!(
                        "unknown log category '{name}' (known: {})",
                        known.join(", ")
                    ));
                }
            }
        }
        self.enabled = if all {
            [on; CATEGORIES.len()]
        } else if on {
            named
        } else {
            std::array::from_fn(|i| self.enabled[i] && !named[i])
        };
        Ok(())
    }
}

/// Calls the logger with an already formatted message (no variadic arguments).
///
/// # Safety
/// `callback` must be the importer's logger and `environment` the value it expects back.
pub unsafe fn send(
    callback: fmi2CallbackLogger,
    environment: fmi2ComponentEnvironment,
    instance_name: &CString,
    status: fmi2Status,
    category: &str,
    message: &str,
) {
    let category = c_string(category);
    let message = c_string(&escape_percent(message));
    // Every string is a valid, NUL-terminated C string that lives for the duration of
    // the call; the caller vouches for the callback and environment.
    callback(
        environment,
        instance_name.as_ptr(),
        status,
        category.as_ptr(),
        message.as_ptr(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percent_is_escaped() {
        assert_eq!(escape_percent("5% of 100%"), "5%% of 100%%");
        assert_eq!(c_string("a\0b").as_bytes(), b"a b");
    }
}
