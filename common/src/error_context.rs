//! I/O and JSON errors that say what was being done (the path, the record), for the roles'
//! error types to wrap: `std::fs::write(&path, text).context_of(|| format!("writing {}",
//! path.display()))?`.

/// An I/O error and what was being done.
#[derive(Debug, thiserror::Error)]
#[error("{what}: {source}")]
pub struct IoError {
    pub what: String,
    #[source]
    pub source: std::io::Error,
}

/// A JSON error and the record it concerned.
#[derive(Debug, thiserror::Error)]
#[error("{what}: {source}")]
pub struct JsonError {
    pub what: String,
    #[source]
    pub source: serde_json::Error,
}

/// Names what was being done when an I/O or JSON call failed.
pub trait Context<T, E> {
    fn context_of(self, what: impl FnOnce() -> String) -> Result<T, E>;
}

impl<T> Context<T, IoError> for std::io::Result<T> {
    fn context_of(self, what: impl FnOnce() -> String) -> Result<T, IoError> {
        self.map_err(|source| IoError { what: what(), source })
    }
}

impl<T> Context<T, JsonError> for serde_json::Result<T> {
    fn context_of(self, what: impl FnOnce() -> String) -> Result<T, JsonError> {
        self.map_err(|source| JsonError { what: what(), source })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_message_names_what_was_done_and_keeps_the_cause() {
        let e = std::fs::read("/nonexistent/geonav").context_of(|| "reading /nonexistent/geonav".into()).unwrap_err();
        assert!(e.to_string().starts_with("reading /nonexistent/geonav: "), "{e}");
        assert_eq!(std::error::Error::source(&e).map(|s| s.to_string()), Some(e.source.to_string()));
    }
}
