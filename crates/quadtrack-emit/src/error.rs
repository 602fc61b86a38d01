//! The one error type of the emitter.

use std::fmt;
use std::path::PathBuf;

/// Everything that can go wrong between reading the export and writing the generated crate.
///
/// The emitter never panics on user input: a malformed or inconsistent export is reported through
/// one of these variants, whose `Display` says what is wrong and where (function, instruction
/// index). [`Error::Internal`] alone means a bug in the emitter itself.
#[derive(Debug)]
#[non_exhaustive]
pub enum Error {
    /// Reading or writing a file failed.
    Io {
        /// The file or folder concerned.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The export is not valid JSON, or its structure does not match the format.
    Json {
        /// What was being read (`the export`, `function common::f`, ...).
        context: String,
        /// serde_json's message, with line and column where it has them.
        message: String,
    },
    /// The `format` field is missing or is not `quadtrack-law-export`.
    Format(String),
    /// The `format_version` is not one this emitter knows.
    FormatVersion {
        /// The version found, as JSON text.
        found: String,
    },
    /// An instruction uses an op name this emitter does not know. It never guesses.
    UnknownOp {
        /// `module::name` of the function.
        function: String,
        /// Index of the instruction in the function's list.
        index: usize,
        /// The op name as written in the export.
        op: String,
    },
    /// One instruction is malformed or breaks the SSA rules (a slot read before it is written,
    /// written twice, an input or output entry out of range, a missing field, ...).
    Instruction {
        /// `module::name` of the function.
        function: String,
        /// Index of the instruction in the function's list.
        index: usize,
        /// What is wrong.
        message: String,
    },
    /// A function as a whole is inconsistent (missing or duplicate output entries, instruction
    /// count, no outputs, ...).
    Function {
        /// `module::name` of the function.
        function: String,
        /// What is wrong.
        message: String,
    },
    /// A name cannot be used in Rust as it is: not an identifier, a keyword, or two names that
    /// collide once converted to Rust's naming conventions.
    Name(String),
    /// A bug in the emitter: it produced tokens that do not parse, or a pass broke the IR.
    Internal(String),
}

impl Error {
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }

    pub(crate) fn instr(function: &str, index: usize, message: impl Into<String>) -> Self {
        Error::Instruction {
            function: function.to_owned(),
            index,
            message: message.into(),
        }
    }

    pub(crate) fn function(function: &str, message: impl Into<String>) -> Self {
        Error::Function {
            function: function.to_owned(),
            message: message.into(),
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Io { path, source } => write!(f, "{}: {source}", path.display()),
            Error::Json { context, message } => write!(f, "malformed JSON in {context}: {message}"),
            Error::Format(msg) => write!(f, "not a quadtrack law export: {msg}"),
            Error::FormatVersion { found } => write!(
                f,
                "unsupported format_version {found}: this quadtrack-emit reads format_version {} only",
                crate::FORMAT_VERSION
            ),
            Error::UnknownOp { function, index, op } => write!(
                f,
                "unknown op {op:?} in function {function}, instruction {index}: \
                 quadtrack-emit does not know this op and will not guess its meaning"
            ),
            Error::Instruction { function, index, message } => {
                write!(f, "function {function}, instruction {index}: {message}")
            }
            Error::Function { function, message } => write!(f, "function {function}: {message}"),
            Error::Name(msg) => write!(f, "{msg}"),
            Error::Internal(msg) => write!(f, "internal error in quadtrack-emit (a bug): {msg}"),
        }
    }
}

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Error::Io { source, .. } => Some(source),
            _ => None,
        }
    }
}

/// The emitter's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
