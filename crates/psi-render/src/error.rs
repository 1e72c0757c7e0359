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
