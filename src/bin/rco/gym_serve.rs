//! `rco gym-serve`: one episode driven from the other end of stdin/stdout, the server side of
//! the Python package's Gymnasium environment (`python/rco/`). It takes `rco run`'s flags;
//! stdout carries the protocol only (observations, then the end with the result).

use std::io::{BufReader, BufWriter};

use rco::cli::GymServeArgs;

pub fn gym_serve(args: GymServeArgs) -> anyhow::Result<()> {
    rco::cli::serve(
        args,
        BufReader::new(std::io::stdin()),
        BufWriter::new(std::io::stdout()),
        BufWriter::new(std::io::stdout()),
    )
}
