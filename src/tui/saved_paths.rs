//! The folder of taught paths: listing the names saved in it, for the teach screen's name
//! prompt.

use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Why the saved paths could not be listed.
#[derive(Debug, Clone, thiserror::Error)]
#[non_exhaustive]
pub enum ListPathsError {
    /// The folder exists but cannot be read.
    #[error("cannot list {}: {source}", dir.display())]
    Unreadable {
        /// The paths folder.
        dir: PathBuf,
        /// What the OS said (shared, so the message carrying it can be cloned).
        source: Arc<std::io::Error>,
    },
}

/// The names of the `.toml` files in `dir`, sorted; none when it does not exist yet.
pub fn list_paths(dir: &Path) -> Result<Vec<String>, ListPathsError> {
    let entries = match std::fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => {
            return Err(ListPathsError::Unreadable {
                dir: dir.to_path_buf(),
                source: Arc::new(e),
            });
        }
    };
    let mut names: Vec<String> = entries
        .filter_map(Result::ok)
        .filter_map(|e| {
            let p = e.path();
            (p.extension().is_some_and(|x| x == "toml"))
                .then(|| p.file_stem().map(|s| s.to_string_lossy().into_owned()))
                .flatten()
        })
        .collect();
    names.sort();
    Ok(names)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn saved_paths_are_listed_by_name() {
        let dir = tempfile::tempdir().unwrap();
        assert!(list_paths(&dir.path().join("none")).unwrap().is_empty());
        for f in ["b.toml", "a.toml", "a-executed-slow.csv", ".hidden.tmp"] {
            std::fs::write(dir.path().join(f), "").unwrap();
        }
        assert_eq!(
            list_paths(dir.path()).unwrap(),
            vec!["a".to_string(), "b".to_string()]
        );
    }

    #[test]
    fn a_file_where_the_folder_should_be_is_named_in_the_error() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("paths");
        std::fs::write(&file, "").unwrap();
        let e = list_paths(&file).unwrap_err();
        let ListPathsError::Unreadable { dir: named, .. } = &e;
        assert_eq!(named, &file);
        assert!(e.to_string().starts_with("cannot list "), "{e}");
    }
}
