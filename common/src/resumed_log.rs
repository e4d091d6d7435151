//! Cutting a CSV log back to what it held at a checkpoint, so that a resumed process appends to
//! it without repeating or tearing a row.

/// The header and every complete row of `text` whose value in column `column` passes `keep`.
/// A torn last line (a crash or a full disk mid-write) goes, and so does a row whose value is
/// not a number. When the header has no such column, every complete row stays. Empty when not
/// even the header is complete.
pub fn rows_where(text: &str, column: &str, keep: impl Fn(u64) -> bool) -> String {
    let mut lines = text.split_inclusive('\n').filter(|l| l.ends_with('\n'));
    let Some(header) = lines.next() else { return String::new() };
    let position = header.trim_end().split(',').position(|c| c == column);
    let mut kept = header.to_string();
    for line in lines {
        let value = position.and_then(|i| line.trim_end().split(',').nth(i)).and_then(|v| v.parse::<u64>().ok());
        if position.is_none() || value.is_some_and(&keep) {
            kept.push_str(line);
        }
    }
    kept
}

#[cfg(test)]
mod tests {
    use super::rows_where;

    #[test]
    fn keeps_the_header_and_the_complete_rows_whose_column_passes() {
        let text = "region,round,loss\nA,0,0.5\nB,0,0.4\nA,1,0.3\nB,1,0.2\nA,2";
        assert_eq!(rows_where(text, "round", |r| r < 1), "region,round,loss\nA,0,0.5\nB,0,0.4\n");
        // A torn last line goes even when its value passes.
        assert_eq!(rows_where(text, "round", |_| true), "region,round,loss\nA,0,0.5\nB,0,0.4\nA,1,0.3\nB,1,0.2\n");
        // So does a row whose value is not a number.
        assert_eq!(rows_where("round,x\n0,1\nx,2\n1,3\n", "round", |r| r < 1), "round,x\n0,1\n");
    }

    #[test]
    fn a_torn_header_leaves_nothing_and_a_missing_column_keeps_every_row() {
        assert_eq!(rows_where("rou", "round", |_| true), "");
        assert_eq!(rows_where("a,b\n1,2\n3,4\n5", "round", |_| false), "a,b\n1,2\n3,4\n");
    }
}
