//! Typed errors of the readers and writers.
//!
//! Every problem with an untrusted file is a [`ReadError`]: the file's name
//! and a [`ReadErrorKind`] that says where ([`Location`]: a 1-based line
//! for text formats, a 0-based byte offset for binary ones) and what was
//! expected. Readers never panic on any input; a panic inside a third-party
//! parser is caught and reported as [`ReadErrorKind::ParserPanicked`].

use std::fmt;
use std::path::PathBuf;

use thiserror::Error;

/// Where in a file a problem was found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Location {
    /// A 1-based line number of a text file.
    Line(u64),
    /// A 0-based byte offset into a binary file.
    Byte(u64),
    /// The problem concerns the file as a whole (or a structured item that
    /// the message names, such as a glTF accessor).
    Whole,
}

impl Location {
    /// `"line N: "`, `"byte N: "`, or nothing for [`Location::Whole`]: the
    /// start of an error message.
    pub fn prefix(&self) -> String {
        match self {
            Location::Whole => String::new(),
            other => format!("{other}: "),
        }
    }
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Location::Line(l) => write!(f, "line {l}"),
            Location::Byte(b) => write!(f, "byte {b}"),
            Location::Whole => write!(f, "the whole file"),
        }
    }
}

/// A mesh file could not be read.
#[derive(Debug, Error)]
#[error("{file}: {kind}")]
pub struct ReadError {
    /// The file's path as given, or `<memory>` for in-memory input.
    pub file: String,
    /// What went wrong, and where.
    #[source]
    pub kind: ReadErrorKind,
}

impl ReadError {
    /// A read error for `file`.
    pub fn new(file: impl Into<String>, kind: ReadErrorKind) -> ReadError {
        ReadError {
            file: file.into(),
            kind,
        }
    }
}

/// What was wrong with a mesh file.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ReadErrorKind {
    /// The file could not be opened or read.
    #[error("cannot read the file: {0}")]
    Io(#[from] std::io::Error),
    /// Neither the extension nor the content tells the format.
    #[error(
        "cannot tell the mesh format from the file name or its content \
         (supported: .obj, .ply, .stl, .gltf, .glb)"
    )]
    UnknownFormat,
    /// A line or record does not follow the format's grammar.
    #[error(
        "{}{message}",
        at.prefix()
    )]
    Syntax {
        /// Where.
        at: Location,
        /// What was expected and what was found.
        message: String,
    },
    /// A token that should be a number is not one.
    #[error(
        "{}`{token}` is not a number (expected {expected})",
        at.prefix()
    )]
    NotANumber {
        /// Where.
        at: Location,
        /// The offending token (shortened to 40 characters).
        token: String,
        /// What the number was for.
        expected: &'static str,
    },
    /// A vertex coordinate is NaN or infinite.
    #[error(
        "{}vertex {vertex} has a non-finite coordinate ({}); coordinates must be finite numbers",
        at.prefix(),
        non_finite_value(*value)
    )]
    NonFinite {
        /// Where the vertex is defined.
        at: Location,
        /// 0-based vertex number.
        vertex: u64,
        /// The offending value.
        value: f64,
    },
    /// A face refers to a vertex that does not exist.
    #[error(
        "{}vertex index {index} is out of range: there are {vertex_count} vertices",
        at.prefix()
    )]
    IndexOutOfRange {
        /// Where the face is.
        at: Location,
        /// The index as written in the file (OBJ: 1-based or negative).
        index: i64,
        /// How many vertices exist at that point.
        vertex_count: u64,
    },
    /// A binary file ends before the data its header or structure promises.
    #[error(
        "{}the file is truncated: reading {what} needs {needed} bytes, \
         but only {available} remain",
        at.prefix()
    )]
    Truncated {
        /// Offset at which the missing data should start.
        at: Location,
        /// What was being read.
        what: String,
        /// Bytes needed from that offset.
        needed: u64,
        /// Bytes that remain from that offset.
        available: u64,
    },
    /// A header declares more items than the file could possibly hold;
    /// nothing was allocated for them.
    #[error(
        "{}the header declares {count} {what}, which need at least {min_bytes} bytes, \
         but the file has only {available} bytes after the header",
        at.prefix()
    )]
    CountExceedsFile {
        /// Where the count is declared.
        at: Location,
        /// What is counted (e.g. `vertex elements`).
        what: String,
        /// The declared count.
        count: u64,
        /// The least number of bytes that many items take.
        min_bytes: u64,
        /// Bytes available after the header.
        available: u64,
    },
    /// The file parses but holds no triangles.
    #[error("the file holds no triangles (an empty mesh cannot be processed)")]
    Empty,
    /// A PLY property has a type this reader does not know, so the layout of
    /// the rest of the file cannot be determined.
    #[error(
        "{}unknown PLY property type `{type_name}` \
         (known: char uchar short ushort int uint float double and int8..float64)",
        at.prefix()
    )]
    UnknownPlyType {
        /// The header line.
        at: Location,
        /// The type as written.
        type_name: String,
    },
    /// A PLY feature that makes the file unreadable here (unknown format,
    /// missing coordinates, a list where a scalar is needed, ...).
    #[error(
        "{}{message}",
        at.prefix()
    )]
    UnsupportedPly {
        /// Where.
        at: Location,
        /// What is unsupported.
        message: String,
    },
    /// A glTF or GLB problem (structure, buffers, accessors).
    #[error("{message}")]
    Gltf {
        /// The problem, with a path to the bad element.
        message: String,
    },
    /// A third-party parser panicked on this input; the panic was contained.
    #[error("the {parser} parser failed on this input ({message}); the file is malformed")]
    ParserPanicked {
        /// Which parser.
        parser: &'static str,
        /// The panic message.
        message: String,
    },
}

impl ReadErrorKind {
    /// Where the problem is, when the error has a location.
    pub fn location(&self) -> Option<Location> {
        match self {
            ReadErrorKind::Syntax { at, .. }
            | ReadErrorKind::NotANumber { at, .. }
            | ReadErrorKind::NonFinite { at, .. }
            | ReadErrorKind::IndexOutOfRange { at, .. }
            | ReadErrorKind::Truncated { at, .. }
            | ReadErrorKind::CountExceedsFile { at, .. }
            | ReadErrorKind::UnknownPlyType { at, .. }
            | ReadErrorKind::UnsupportedPly { at, .. } => Some(*at),
            _ => None,
        }
    }
}

/// A mesh could not be written.
#[derive(Debug, Error)]
#[error("{}: {kind}", file.display())]
pub struct WriteError {
    /// The destination path.
    pub file: PathBuf,
    /// What went wrong.
    #[source]
    pub kind: WriteErrorKind,
}

/// What went wrong while writing a mesh.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum WriteErrorKind {
    /// Creating, writing or renaming the file failed.
    #[error("cannot write the file: {0}")]
    Io(#[from] std::io::Error),
    /// The extension does not name a writable format.
    #[error("cannot tell the output format from the file name (writable: .ply, .obj, .glb)")]
    UnknownFormat,
    /// The format can be read but not written.
    #[error("writing {0} is not supported (writable: .ply, .obj, .glb)")]
    Unwritable(&'static str),
    /// The mesh is not valid (empty, bad index, non-finite coordinate).
    #[error("the mesh is not valid: {0}")]
    InvalidMesh(#[from] uts_mesh::MeshError),
    /// The mesh is too large for the format (GLB is limited to 4 GiB).
    #[error("the mesh is too large for {format}: {message}")]
    TooLarge {
        /// The format.
        format: &'static str,
        /// Which limit.
        message: String,
    },
}

/// A short printable form of an untrusted token for error messages.
pub(crate) fn excerpt(token: &str) -> String {
    let mut s: String = token.chars().take(40).collect();
    if token.chars().count() > 40 {
        s.push('…');
    }
    s
}

/// How [`ReadErrorKind::NonFinite`] shows the value: NaN and infinities as
/// they are, a number that is finite but beyond `f32` (a `1e300` in a PLY
/// `double`) in scientific notation with the reason, not its 300 digits.
fn non_finite_value(v: f64) -> String {
    if v.is_finite() {
        format!("{v:e}, beyond the f32 range")
    } else {
        format!("{v}")
    }
}
