//! The reproduction table of `docs/model.md`: every row within its tolerance.

use hydrodrive_core::paper::{Cases, table_text};

#[test]
fn every_row_of_the_reproduction_table_passes() {
    let cases = Cases::run().expect("the paper cases run");
    let rows = cases.table();
    assert_eq!(rows.len(), 24, "every row of the two tables");
    let failed: Vec<_> = rows.iter().filter(|r| !r.pass).collect();
    assert!(failed.is_empty(), "failing rows:\n{}", table_text(&rows));
}
