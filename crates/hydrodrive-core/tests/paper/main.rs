//! The model against the paper: its reproduction table, and every number the shipped lessons
//! quote.

#[path = "../../../../tests/common/mod.rs"]
mod common;

mod lessons;
mod paper_table;
