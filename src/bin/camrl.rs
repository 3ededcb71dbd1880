//! The `camrl` command line.
fn main() {}
