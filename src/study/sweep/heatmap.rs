//! The heat map of a two-key grid (`sweep_heatmap.png`): per cell, the mean over the other
//! points (the seeds) of the max-over-joints RMS e after the transient.

use std::path::Path;

use super::{SweepAxis, SweepRow, SEED_KEY};
use crate::plot::{self, PlotError};
use crate::study::CellStatus;

/// The two axes of the heat map: the keys other than [`SEED_KEY`] with several values, when
/// there are exactly two.
pub(in crate::study) fn heatmap_axes(axes: &[SweepAxis]) -> Option<(usize, usize)> {
    let varying: Vec<usize> = (0..axes.len())
        .filter(|&i| axes[i].param != SEED_KEY && axes[i].values.len() > 1)
        .collect();
    match varying[..] {
        [a, b] => Some((a, b)),
        _ => None,
    }
}

/// Draws the heat map of `rows` (in [`grid_points`](crate::study::grid_points) order) over axes `a`
/// (rows of the map) and `b` (columns).
pub(in crate::study) fn draw_heatmap(
    png: &Path,
    axes: &[SweepAxis],
    (a, b): (usize, usize),
    rows: &[SweepRow],
) -> Result<(), PlotError> {
    let (na, nb) = (axes[a].values.len(), axes[b].values.len());
    // Which cell each point falls in: its index along axis a and along axis b.
    let strides: Vec<usize> = (0..axes.len())
        .map(|i| axes[i + 1..].iter().map(|x| x.values.len()).product())
        .collect();
    let mut sums = vec![vec![(0.0, 0usize, 0usize); nb]; na];
    for (k, row) in rows.iter().enumerate() {
        let (i, j) = ((k / strides[a]) % na, (k / strides[b]) % nb);
        let cell = &mut sums[i][j];
        cell.2 += 1;
        if let (true, Some(e)) = (row.status == CellStatus::Completed, row.max_rms_e_rad()) {
            cell.0 += e;
            cell.1 += 1;
        }
    }
    let cells: Vec<Vec<plot::HeatCell>> = sums
        .iter()
        .map(|line| {
            line.iter()
                .map(|&(sum, ok, all)| plot::HeatCell {
                    value: (ok > 0).then(|| sum / ok as f64 * 1e3),
                    note: (ok < all).then(|| format!("{ok}/{all} runs")),
                })
                .collect()
        })
        .collect();
    let seeds = axes
        .iter()
        .find(|x| x.param == SEED_KEY)
        .map_or(1, |x| x.values.len());
    // The keys held at one value, named in the title.
    let fixed: Vec<String> = axes
        .iter()
        .filter(|x| x.param != SEED_KEY && x.values.len() == 1)
        .map(|x| format!("{}={}", x.param, x.values[0]))
        .collect();
    let fixed = if fixed.is_empty() {
        String::new()
    } else {
        format!(", {}", fixed.join(", "))
    };
    plot::heatmap(
        png,
        &plot::HeatMap {
            title: &format!(
                "max-joint RMS e after the transient (mrad), mean of {seeds} seed{}{fixed}",
                if seeds == 1 { "" } else { "s" }
            ),
            y_label: &axes[a].param,
            y_ticks: &axes[a].values,
            x_label: &axes[b].param,
            x_ticks: &axes[b].values,
            cells: &cells,
        },
    )
}
