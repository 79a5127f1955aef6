//! Which database a store opens, as `--database` names it: a SQLite file (a path or a
//! `sqlite://` URL) or a PostgreSQL server (`postgres://` or `postgresql://`).

use std::ffi::OsString;
use std::fmt;
use std::path::{Path, PathBuf};
use std::str::FromStr;

/// A database the store can open.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Database {
    /// A SQLite file, created if missing.
    Sqlite(PathBuf),
    /// A PostgreSQL connection URL, passed to the driver as given.
    Postgres(String),
}

/// `--database` named a URL of a kind tagsight has no driver for.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "unsupported database URL scheme {scheme:?}: use a SQLite file path, sqlite://PATH or postgres://USER@HOST/DATABASE"
)]
pub struct UnsupportedDatabase {
    pub scheme: String,
}

impl Database {
    /// As `--database` takes it back: unlike `Display`, with a password left in.
    pub fn to_cli_arg(&self) -> OsString {
        match self {
            Self::Sqlite(path) => path.clone().into_os_string(),
            Self::Postgres(url) => url.into(),
        }
    }
}

impl FromStr for Database {
    type Err = UnsupportedDatabase;

    fn from_str(text: &str) -> Result<Self, Self::Err> {
        let Some((scheme, rest)) = text.split_once("://") else {
            return Ok(Self::Sqlite(PathBuf::from(text)));
        };
        match scheme.to_ascii_lowercase().as_str() {
            "postgres" | "postgresql" => Ok(Self::Postgres(text.to_owned())),
            "sqlite" => Ok(Self::Sqlite(PathBuf::from(rest))),
            _ => Err(UnsupportedDatabase {
                scheme: scheme.to_owned(),
            }),
        }
    }
}

impl From<PathBuf> for Database {
    fn from(path: PathBuf) -> Self {
        Self::Sqlite(path)
    }
}

impl From<&Path> for Database {
    fn from(path: &Path) -> Self {
        Self::Sqlite(path.to_owned())
    }
}

/// For messages and logs: a PostgreSQL URL's password is never shown.
impl fmt::Display for Database {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Sqlite(path) => write!(f, "{}", path.display()),
            Self::Postgres(url) => f.write_str(&without_password(url)),
        }
    }
}

/// `scheme://user:secret@host/…` as `scheme://user:***@host/…`.
fn without_password(url: &str) -> String {
    let Some((scheme, rest)) = url.split_once("://") else {
        return url.to_owned();
    };
    let authority_end = rest.find('/').unwrap_or(rest.len());
    let Some(at) = rest[..authority_end].rfind('@') else {
        return url.to_owned();
    };
    match rest[..at].split_once(':') {
        Some((user, _)) => format!("{scheme}://{user}:***{}", &rest[at..]),
        None => url.to_owned(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_path_or_a_sqlite_url_is_a_sqlite_file() {
        assert_eq!(
            "tagsight.db".parse::<Database>().unwrap(),
            Database::Sqlite("tagsight.db".into())
        );
        assert_eq!(
            "/var/lib/tagsight/t.db".parse::<Database>().unwrap(),
            Database::Sqlite("/var/lib/tagsight/t.db".into())
        );
        assert_eq!(
            "sqlite:///var/lib/t.db".parse::<Database>().unwrap(),
            Database::Sqlite("/var/lib/t.db".into())
        );
        assert_eq!(
            "sqlite://t.db".parse::<Database>().unwrap(),
            Database::Sqlite("t.db".into())
        );
    }

    #[test]
    fn a_postgres_url_is_kept_whole() {
        for url in [
            "postgres://postgres@127.0.0.1:5432/test",
            "postgresql://u:p@db/tagsight?sslmode=require",
            "POSTGRES://db/x",
        ] {
            assert_eq!(
                url.parse::<Database>().unwrap(),
                Database::Postgres(url.into())
            );
        }
    }

    #[test]
    fn the_cli_argument_parses_back_to_the_same_database() {
        for text in [
            "t.db",
            "postgres://tag:s3cret@db:5432/x?options[search_path]=s",
        ] {
            let db: Database = text.parse().unwrap();
            let arg = db.to_cli_arg().into_string().unwrap();
            assert_eq!(arg.parse::<Database>().unwrap(), db);
        }
    }

    #[test]
    fn another_scheme_is_refused_by_name() {
        let refused = "mysql://db/x".parse::<Database>().unwrap_err();
        assert_eq!(refused.scheme, "mysql");
        assert!(refused.to_string().contains("postgres://"), "{refused}");
    }

    #[test]
    fn the_password_is_never_displayed() {
        let db: Database = "postgres://tag:s3cret@db:5432/x".parse().unwrap();
        assert_eq!(db.to_string(), "postgres://tag:***@db:5432/x");
        let db: Database = "postgres://tag@db/x".parse().unwrap();
        assert_eq!(db.to_string(), "postgres://tag@db/x");
        let db: Database = "postgres://db/x?user=a@b".parse().unwrap();
        assert_eq!(db.to_string(), "postgres://db/x?user=a@b");
    }
}
