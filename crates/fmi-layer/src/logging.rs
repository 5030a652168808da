//! Logging through the importer's logger only: FMI 2.0's `fmi2CallbackLogger` or FMI
//! 3.0's `fmi3LogMessageCallback`, with the same categories and switches.
//!
//! Messages are formatted in Rust and passed as the message string with no variadic
//! arguments. FMI 2.0: `%` is escaped as `%%` because importers run the message through
//! printf. FMI 3.0: the message is not a format; `#` is escaped as `##` (`#<vr>#` refers
//! to a variable there).

#![allow(non_upper_case_globals)]

use super::fmi3::types::{fmi3LogMessageCallback, LogMessage};
use super::state_machine::Api;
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

/// The number of categories ([`Category`]); a model's table
/// ([`crate::model::ModelInfo::log_categories`]) has one more, the switch of all.
pub const CATEGORY_COUNT: usize = 5;

/// A model's (name, description) of each category, by `Category as usize`, then the
/// name that switches them all.
pub type Categories = [(&'static str, &'static str); CATEGORY_COUNT + 1];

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

/// Escapes `#` for FMI 3.0's logger, where `#<vr>#` names a variable.
pub fn escape_hash(text: &str) -> String {
    text.replace('#', "##")
}

/// Where messages go.
#[derive(Clone, Copy)]
enum Sink {
    Fmi2(fmi2CallbackLogger),
    /// FMI 3.0 allows a NULL logger: then nothing is logged.
    Fmi3(LogMessage),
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
///
/// FMI 3.0 (section 2.3.1, `fmi3SetDebugLogging`) differs in one rule: `loggingOn =
/// fmi3True` with named categories switches those on and leaves the others as they were
/// (its example switches all off first to log one category only).
pub struct Logger {
    sink: Sink,
    environment: fmi2ComponentEnvironment,
    instance_name: CString,
    categories: &'static Categories,
    enabled: [bool; CATEGORY_COUNT],
}

impl Logger {
    pub fn new(
        callback: fmi2CallbackLogger,
        environment: fmi2ComponentEnvironment,
        instance_name: &str,
        categories: &'static Categories,
        logging_on: bool,
    ) -> Self {
        Logger {
            sink: Sink::Fmi2(callback),
            environment,
            instance_name: c_string(instance_name),
            categories,
            enabled: [logging_on; CATEGORY_COUNT],
        }
    }

    /// A logger for an FMI 3.0 instance (`callback` may be NULL: nothing is logged).
    pub fn new_fmi3(
        callback: LogMessage,
        environment: fmi2ComponentEnvironment,
        instance_name: &str,
        categories: &'static Categories,
        logging_on: bool,
    ) -> Self {
        Logger {
            sink: Sink::Fmi3(callback),
            environment,
            instance_name: c_string(instance_name),
            categories,
            enabled: [logging_on; CATEGORY_COUNT],
        }
    }

    /// The standard whose logger this is.
    pub fn api(&self) -> Api {
        match self.sink {
            Sink::Fmi2(_) => Api::Fmi2,
            Sink::Fmi3(_) => Api::Fmi3,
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
        let name = self.categories[category as usize].0;
        // SAFETY: callback and environment came from the importer at instantiation.
        unsafe {
            match self.sink {
                Sink::Fmi2(callback) => send(
                    callback,
                    self.environment,
                    &self.instance_name,
                    status,
                    name,
                    message,
                ),
                Sink::Fmi3(Some(callback)) => send3(
                    callback,
                    self.environment,
                    status,
                    name,
                    &fmi3_text(message),
                ),
                Sink::Fmi3(None) => {}
            }
        }
    }

    /// Applies `fmi2SetDebugLogging`; unknown names are refused and nothing changes.
    pub fn set_debug_logging(&mut self, on: bool, names: &[&str]) -> Result<(), String> {
        let mut named = [false; CATEGORY_COUNT];
        let mut all = names.is_empty();
        let switches = &self.categories[..CATEGORY_COUNT];
        let log_all = self.categories[CATEGORY_COUNT].0;
        for name in names {
            if *name == log_all {
                all = true;
                continue;
            }
            match switches.iter().position(|(n, _)| n == name) {
                Some(i) => named[i] = true,
                None => {
                    let known: Vec<&str> = self.categories.iter().map(|(n, _)| *n).collect();
                    return Err(format!(
                        "unknown log category '{name}' (known: {})",
                        known.join(", ")
                    ));
                }
            }
        }
        self.enabled = if all {
            [on; CATEGORY_COUNT]
        } else if on && self.api() == Api::Fmi2 {
            named
        } else if on {
            std::array::from_fn(|i| self.enabled[i] || named[i])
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

/// A model's message as an FMI 3.0 instance logs it: the model speaks of the FMI 2.0
/// call that FMI 3.0 merged into `fmi3EnterInitializationMode`.
fn fmi3_text(message: &str) -> std::borrow::Cow<'_, str> {
    if message.contains("fmi2SetupExperiment") {
        message
            .replace("fmi2SetupExperiment", "fmi3EnterInitializationMode")
            .into()
    } else {
        message.into()
    }
}

/// Calls an FMI 3.0 logger with a message (`#` escaped here).
///
/// # Safety
/// `callback` must be the importer's logger and `environment` the value it expects back.
pub unsafe fn send3(
    callback: fmi3LogMessageCallback,
    environment: fmi2ComponentEnvironment,
    status: fmi2Status,
    category: &str,
    message: &str,
) {
    let category = c_string(category);
    let message = c_string(&escape_hash(message));
    callback(environment, status, category.as_ptr(), message.as_ptr())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::STANDARD_LOG_CATEGORIES;

    #[test]
    fn percent_is_escaped() {
        assert_eq!(escape_percent("5% of 100%"), "5%% of 100%%");
        assert_eq!(c_string("a\0b").as_bytes(), b"a b");
        assert_eq!(escape_hash("#3# and ##"), "##3## and ####");
    }

    unsafe extern "C" fn ignore(
        _: fmi2ComponentEnvironment,
        _: fmi2String,
        _: fmi2Status,
        _: fmi2String,
        _: fmi2String,
    ) {
    }

    #[test]
    fn switching_named_categories_on_differs_between_the_standards() {
        let mut two = Logger::new(
            fixed_args_logger(ignore),
            std::ptr::null_mut(),
            "x",
            &STANDARD_LOG_CATEGORIES,
            true,
        );
        let mut three = Logger::new_fmi3(
            None,
            std::ptr::null_mut(),
            "x",
            &STANDARD_LOG_CATEGORIES,
            true,
        );
        for l in [&mut two, &mut three] {
            l.set_debug_logging(false, &["logEvents"]).unwrap();
            l.set_debug_logging(true, &["logEvents"]).unwrap();
        }
        // FMI 2.0: only the named ones; FMI 3.0: the named ones in addition.
        assert!(two.enabled(Category::Events) && !two.enabled(Category::StatusError));
        assert!(three.enabled(Category::Events) && three.enabled(Category::StatusError));
    }
}
