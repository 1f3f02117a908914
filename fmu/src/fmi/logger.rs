//! Logging through the importer's callback, and the log categories (`<LogCategories>` of both
//! descriptions).
//!
//! Messages are always passed as data: the callback's format argument is the constant `"%s"`
//! and the text is its one variadic argument, so a `%` in a message can never be interpreted.
//!
//! Filtering (FMI 2.0 §2.1.5): messages with status ≥ fmi2Warning are passed unless their
//! category was switched off explicitly with fmi2SetDebugLogging; debug messages (status OK)
//! only when debug logging is on and their category (or `logAll`) is enabled.

use crate::fmi::func::Status;
use crate::fmi2::types::{fmi2CallbackLogger, fmi2ComponentEnvironment};
use crate::fmi3::types::{fmi3InstanceEnvironment, fmi3LogMessageCallback};
use std::ffi::CString;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Category {
    StatusWarning = 0,
    StatusDiscard = 1,
    StatusError = 2,
    StatusFatal = 3,
    Events = 4,
    Calls = 5,
    Solver = 6,
    All = 7,
}

const NCAT: usize = 8;

/// Log categories (name, description): one row per [`Category`], in its order; the first four
/// carry messages of that status.
pub const LOG_CATEGORIES: &[(&str, &str)] = &[
    ("logStatusWarning", "Messages with status fmi2Warning"),
    ("logStatusDiscard", "Messages with status fmi2Discard (solver could not complete a step)"),
    ("logStatusError", "Messages with status fmi2Error (refused calls, bad input)"),
    ("logStatusFatal", "Messages with status fmi2Fatal (broken instance, caught panic)"),
    ("logEvents", "Mode changes of the instance (initialization, termination, reset, FMU state)"),
    ("logCalls", "Every call of an fmi2 function with its arguments"),
    ("logSolver", "Internal solver statistics per communication step"),
    ("logAll", "All debug messages"),
];
const _: () = assert!(LOG_CATEGORIES.len() == NCAT);

impl Category {
    pub fn name(self) -> &'static str {
        LOG_CATEGORIES[self as usize].0
    }

    /// The status category of a status (OK maps to `logAll`).
    pub fn of_status(s: Status) -> Category {
        match s {
            Status::Ok => Category::All,
            Status::Warning => Category::StatusWarning,
            Status::Discard => Category::StatusDiscard,
            Status::Error => Category::StatusError,
            Status::Fatal => Category::StatusFatal,
        }
    }

    fn is_status(self) -> bool {
        (self as usize) < 4
    }
}

/// Where messages go.
pub enum Sink {
    /// The importer's fmi2CallbackLogger.
    Callback { logger: fmi2CallbackLogger, env: fmi2ComponentEnvironment },
    /// The importer's fmi3LogMessageCallback.
    Fmi3 { log_message: fmi3LogMessageCallback, env: fmi3InstanceEnvironment },
    /// Collected in memory (Rust tests and tools).
    Memory(Vec<(Status, &'static str, String)>),
}

/// The importer's logger callback, detached from the [`Logger`] (see [`Logger::echo`]).
pub struct Echo {
    sink: Sink,
    instance_name: CString,
}

impl Echo {
    /// Passes one message with the category of its status (as [`Logger::log`]).
    pub fn status(&self, status: Status, msg: &str) {
        emit(&self.sink, &self.instance_name, status, Category::of_status(status), msg);
    }
}

/// Passes one message to the importer's callback (a memory sink is not one).
fn emit(sink: &Sink, instance_name: &CString, status: Status, cat: Category, msg: &str) {
    let category = c_string(cat.name());
    let text = c_string(msg);
    match sink {
        // SAFETY: the importer's logger, called with valid NUL-terminated strings that outlive
        // the call; the format is the constant "%s".
        Sink::Callback { logger: Some(f), env } => unsafe {
            f(*env, instance_name.as_ptr(), status.to_c(), category.as_ptr(), c"%s".as_ptr(), text.as_ptr());
        },
        // SAFETY: as above; FMI 3.0 messages are plain text.
        Sink::Fmi3 { log_message: Some(f), env } => unsafe {
            f(*env, status.to_c(), category.as_ptr(), text.as_ptr());
        },
        _ => {}
    }
}

pub struct Logger {
    sink: Sink,
    instance_name: CString,
    debug_on: bool,
    enabled: [bool; NCAT],
}

fn c_string(s: &str) -> CString {
    CString::new(s.replace('\0', "\\0")).unwrap_or_default()
}

impl Logger {
    pub fn new(sink: Sink, instance_name: &str, logging_on: bool) -> Self {
        Self { sink, instance_name: c_string(instance_name), debug_on: logging_on, enabled: [true; NCAT] }
    }

    /// Would a message of this status and category be passed on? (Check before formatting.)
    pub fn wants(&self, status: Status, cat: Category) -> bool {
        if status >= Status::Warning {
            self.enabled[cat as usize]
        } else {
            self.debug_on && (self.enabled[cat as usize] || self.enabled[Category::All as usize])
        }
    }

    pub fn log(&mut self, status: Status, cat: Category, msg: &str) {
        if !self.wants(status, cat) {
            return;
        }
        match &mut self.sink {
            Sink::Memory(v) => v.push((status, cat.name(), msg.to_string())),
            sink => emit(sink, &self.instance_name, status, cat, msg),
        }
    }

    /// Logs a message with the category of its status.
    pub fn status(&mut self, status: Status, msg: &str) {
        self.log(status, Category::of_status(status), msg);
    }

    /// fmi2SetDebugLogging. Unknown category names are an error and change nothing.
    pub fn set_debug_logging(&mut self, on: bool, categories: &[String]) -> Result<(), String> {
        let mut idx = Vec::with_capacity(categories.len());
        for c in categories {
            match LOG_CATEGORIES.iter().position(|(n, _)| n == c) {
                Some(i) => idx.push(i),
                None => return Err(format!("unknown log category \"{c}\"")),
            }
        }
        if idx.is_empty() {
            self.debug_on = on;
            self.enabled = [true; NCAT];
        } else if on {
            self.debug_on = true;
            for (i, e) in self.enabled.iter_mut().enumerate() {
                if idx.contains(&i) {
                    *e = true;
                } else if !Category::is_status(Self::cat(i)) {
                    *e = false;
                }
            }
        } else {
            for i in idx {
                self.enabled[i] = false;
            }
        }
        Ok(())
    }

    fn cat(i: usize) -> Category {
        [
            Category::StatusWarning,
            Category::StatusDiscard,
            Category::StatusError,
            Category::StatusFatal,
            Category::Events,
            Category::Calls,
            Category::Solver,
            Category::All,
        ][i]
    }

    /// A detached copy of the callback sink, for the one message that must be logged while
    /// another thread holds the instance ("called concurrently"). `None` for a memory sink.
    pub fn echo(&self) -> Option<Echo> {
        let sink = match &self.sink {
            Sink::Callback { logger, env } => Sink::Callback { logger: *logger, env: *env },
            Sink::Fmi3 { log_message, env } => Sink::Fmi3 { log_message: *log_message, env: *env },
            Sink::Memory(_) => return None,
        };
        Some(Echo { sink, instance_name: self.instance_name.clone() })
    }

    /// Messages collected by a [`Sink::Memory`] logger.
    pub fn messages(&self) -> &[(Status, &'static str, String)] {
        match &self.sink {
            Sink::Memory(v) => v,
            Sink::Callback { .. } | Sink::Fmi3 { .. } => &[],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn filtering_follows_set_debug_logging() {
        let mut l = Logger::new(Sink::Memory(Vec::new()), "x", false);
        l.log(Status::Ok, Category::Calls, "hidden");
        l.status(Status::Error, "shown");
        assert_eq!(l.messages().len(), 1);
        l.set_debug_logging(true, &["logCalls".into()]).unwrap();
        l.log(Status::Ok, Category::Calls, "call");
        l.log(Status::Ok, Category::Solver, "not listed");
        assert_eq!(l.messages().len(), 2);
        l.set_debug_logging(false, &["logStatusError".into()]).unwrap();
        l.status(Status::Error, "switched off");
        assert_eq!(l.messages().len(), 2);
        assert!(l.set_debug_logging(true, &["nope".into()]).is_err());
        l.set_debug_logging(true, &[]).unwrap();
        l.log(Status::Ok, Category::Solver, "all on");
        l.status(Status::Error, "on again");
        assert_eq!(l.messages().len(), 4);
        assert_eq!(l.messages()[3].1, "logStatusError");
    }
}
