//! Helpers shared by the end-to-end tests: run the binary in a folder, read its output.

#![allow(dead_code)]

use std::path::Path;
use std::process::{Command, Output};

use mountsweep::model::{Model, ModelSource};
use polars::prelude::DataFrame;
use polars_io::SerReader;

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

/// A checked model: `preset` with the `--set` arguments `sets` applied in order.
pub fn model(preset: &str, sets: &[&str]) -> Model {
    let mut source = ModelSource::preset(preset).unwrap();
    for s in sets {
        source.set_arg(s).unwrap();
    }
    source.build().unwrap()
}

/// A Parquet table, whole.
pub fn read(path: &Path) -> DataFrame {
    let file = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    polars_io::parquet::read::ParquetReader::new(file)
        .finish()
        .unwrap()
}

/// The table without `elapsed_s`, the one column allowed to differ between runs.
pub fn without_time(df: &DataFrame) -> DataFrame {
    df.drop("elapsed_s").unwrap()
}

/// Splits a printed command line (a `simulate` command to reproduce a row), honouring single
/// quotes.
pub fn split(command: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut word = String::new();
    let mut quoted = false;
    for c in command.chars() {
        match c {
            '\'' => quoted = !quoted,
            ' ' if !quoted => {
                if !word.is_empty() {
                    out.push(std::mem::take(&mut word));
                }
            }
            _ => word.push(c),
        }
    }
    if !word.is_empty() {
        out.push(word);
    }
    out
}

/// mountsweep's key-value metadata of a Parquet file, without the Arrow schema the writer adds
/// (which a copy must not carry over to a frame of other columns).
pub fn metadata(path: &Path) -> Vec<(String, String)> {
    let file = std::fs::File::open(path).unwrap();
    polars_io::parquet::read::ParquetReader::new(file)
        .get_metadata()
        .unwrap()
        .key_value_metadata()
        .clone()
        .unwrap_or_default()
        .into_iter()
        .filter(|kv| !kv.key.starts_with("ARROW:"))
        .map(|kv| (kv.key, kv.value.unwrap_or_default()))
        .collect()
}
