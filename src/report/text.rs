//! Columns of the plain-text tables the reports render: widths counted in characters as a
//! terminal shows them (combining marks such as the dot of q̇ take no column).

/// Left-aligns `text` in `width` columns, not counting combining marks (the dot of q̇).
pub(crate) fn pad(text: &str, width: usize) -> String {
    let shown = text
        .chars()
        .filter(|c| !('\u{0300}'..='\u{036f}').contains(c))
        .count();
    format!("{text}{}", " ".repeat(width.saturating_sub(shown)))
}

/// Right-aligns `text` in `width` columns, not counting combining marks.
pub(crate) fn lpad(text: &str, width: usize) -> String {
    let padded = pad(text, width);
    let fill = padded.len() - text.len();
    format!("{}{text}", " ".repeat(fill))
}
