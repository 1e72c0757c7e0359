use std::path::PathBuf;

/// Everything that can go wrong, each with a message fit for one line.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// Reading or writing a file failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The mesh file could not be parsed.
    #[error("{}: not a readable VTK file: {message}", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// What the reader said.
        message: String,
    },
    /// The mesh parsed but is not something psi-render can render.
    #[error("{}: {message}", path.display())]
    Mesh {
        /// The file (or `<memory>`).
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// The transfer function is malformed.
    #[error("{}: bad transfer function: {message}", path.display())]
    TransferFunction {
        /// The file (or `<memory>`).
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// The camera or image size is unusable.
    #[error("{0}")]
    Camera(String),
    /// A command-line argument is unusable.
    #[error("{0}")]
    Usage(String),
    /// The Ψ table could not be loaded.
    #[error(transparent)]
    Table(#[from] psi_lookup::TableError),
    /// The render was interrupted (Ctrl-C); nothing was written.
    #[error("interrupted; nothing was written")]
    Cancelled,
    /// Encoding the PNG failed.
    #[error("{}: cannot encode PNG: {message}", path.display())]
    Png {
        /// The file.
        path: PathBuf,
        /// What the encoder said.
        message: String,
    },
}

impl Error {
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Error {
        Error::Io {
            path: path.into(),
            source,
        }
    }
}

/// The longest message a reader error keeps, in characters: longer ones
/// keep their first [`HEAD`] and last [`TAIL`] characters (what failed is
/// said first, whose reading it is last). Messages quote the file (an
/// array's name, the text vtkio's deserializer met), and a fuzzed file's
/// quote ran to 131,676 characters (session 17).
const MAX_CHARS: usize = 400;
const HEAD: usize = 300;
const TAIL: usize = 80;

/// `message` fit for one line: control characters escaped (`\n`, `\u{1}`)
/// and at most [`MAX_CHARS`] characters.
pub(crate) fn one_line(message: String) -> String {
    let escaped: String = if message.chars().any(char::is_control) {
        message
            .chars()
            .map(|c| {
                if c.is_control() {
                    c.escape_default().to_string()
                } else {
                    c.to_string()
                }
            })
            .collect()
    } else {
        message
    };
    let count = escaped.chars().count();
    if count <= MAX_CHARS {
        return escaped;
    }
    let head: String = escaped.chars().take(HEAD).collect();
    let tail: String = escaped.chars().skip(count - TAIL).collect();
    format!("{head} … ({} characters) … {tail}", count - HEAD - TAIL)
}

#[cfg(test)]
mod tests {
    use super::one_line;

    #[test]
    fn a_message_is_one_line_of_at_most_400_characters_and_some() {
        assert_eq!(one_line("short".into()), "short");
        assert_eq!(one_line("a\nb\u{1}c".into()), "a\\nb\\u{1}c");
        let long = format!("start {} end", "é".repeat(100_000));
        let line = one_line(long);
        assert!(line.starts_with("start éé"), "{line}");
        assert!(line.ends_with("éé end"), "{line}");
        assert!(line.contains(" … (99630 characters) … "), "{line}");
        assert!(line.chars().count() < 440, "{}", line.chars().count());
    }
}
