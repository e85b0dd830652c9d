//! RRBot demo command-line tool.
fn main() {}
