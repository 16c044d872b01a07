//! Helpers shared by the end-to-end tests: run the binary in a folder, read its output.

#![allow(dead_code)]

use std::path::Path;
use std::process::{Command, Output};

/// Runs `mountsweep ARGS` in `dir`.
pub fn mountsweep(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mountsweep"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the binary runs")
}

pub fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}
