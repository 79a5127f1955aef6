//! The address a `tagsight serve` process says it listens on: shared by the tests and benches
//! that run the real binary (each is its own crate, so they include this file by path).

use std::io::{BufRead, BufReader};
use std::process::Child;

/// Reads the first line of `child`'s piped stdout, "tagsight listening on URL", and returns the
/// URL.
pub fn listening_url(child: &mut Child) -> String {
    let stdout = child.stdout.take().expect("piped stdout");
    let mut line = String::new();
    BufReader::new(stdout)
        .read_line(&mut line)
        .expect("tagsight says where it listens");
    line.trim()
        .strip_prefix("tagsight listening on ")
        .unwrap_or_else(|| panic!("unexpected first line {line:?}"))
        .to_owned()
}
