//! Errors of loading and checking configuration files.
use std::path::{Path, PathBuf};

/// A configuration file could not be used. Every variant names the file; `Invalid` names the key.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("cannot read {path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The file is not valid TOML for this schema (unknown key, wrong type, missing key).
    #[error("{path}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// The parser's message, with line, column and key.
        message: String,
    },
    /// A key has a value outside its allowed range.
    #[error("{path}: `{key}` {message}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// Dotted key, e.g. `resolver.hysteresis`.
        key: String,
        /// What is wrong and what is allowed.
        message: String,
    },
}

impl ConfigError {
    /// The text of the file `path`.
    pub fn read(path: &Path) -> Result<String, Self> {
        std::fs::read_to_string(path).map_err(|source| ConfigError::Read { path: path.into(), source })
    }

    /// `text` (the file `path`'s) as TOML of type `T`.
    pub fn parse_toml<T: serde::de::DeserializeOwned>(text: &str, path: &Path) -> Result<T, Self> {
        toml::from_str(text).map_err(|e| ConfigError::Parse { path: path.into(), message: e.to_string() })
    }

    /// The process exit code for `error`: 2 when a [`ConfigError`] is in its chain (a bad
    /// configuration, refused before any shared memory exists), else 1.
    pub fn exit_code(error: &anyhow::Error) -> i32 {
        if error.chain().any(|c| c.downcast_ref::<ConfigError>().is_some()) {
            2
        } else {
            1
        }
    }
}
