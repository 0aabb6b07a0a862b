//! MODEL.md's reproduction table: every row within its tolerance.

use hydrodrive::reproduce::{Cases, table_text};

#[test]
fn every_row_of_the_reproduction_table_passes() {
    let cases = Cases::run().expect("the paper cases run");
    let rows = cases.table();
    assert_eq!(rows.len(), 24, "every row of MODEL.md's two tables");
    let failed: Vec<_> = rows.iter().filter(|r| !r.pass).collect();
    assert!(failed.is_empty(), "failing rows:\n{}", table_text(&rows));
}

#[test]
fn figures_are_written_as_png() {
    let cases = Cases::run().expect("the paper cases run");
    let dir = std::env::temp_dir().join(format!("hydrodrive-figs-{}", std::process::id()));
    let files = cases.write_figures(&dir).expect("figures");
    assert_eq!(files.len(), 10, "Figs. 7-11 and 14-18");
    for f in &files {
        let bytes = std::fs::read(f).expect("written");
        assert_eq!(
            &bytes[..8],
            b"\x89PNG\r\n\x1a\n",
            "{} is a PNG",
            f.display()
        );
        assert!(bytes.len() > 10_000, "{} has content", f.display());
    }
    let _ = std::fs::remove_dir_all(&dir);
}
