//! `network.png`: what the networks do along a run, from `network.csv` ([`ColumnCurves`]).

use std::path::Path;

use super::data::MAX_BUCKETS;
use super::style::{figure, panel, Series, ACTUAL, DESIRED, TAU, TAU_N};
use super::PlotError;

/// Named columns of a CSV, each decimated by min/max buckets like [`PlotData`](super::PlotData); non-finite
/// samples (a diagnostic that is undefined at the first step) are left out.
#[derive(Debug, Clone, Default)]
pub struct ColumnCurves {
    curves: Vec<(String, Vec<(f64, f64)>)>,
}

impl ColumnCurves {
    /// Reads `names` (and `t`) from `csv`; a missing column is an error naming it.
    pub fn from_csv(csv: &Path, names: &[String]) -> Result<Self, PlotError> {
        let fail = |reason: String| PlotError::Read {
            path: csv.to_path_buf(),
            reason,
        };
        let open = || csv::Reader::from_path(csv).map_err(|e| fail(e.to_string()));
        let n = open()?.records().count();
        let bucket = n.div_ceil(MAX_BUCKETS).max(1);
        let mut reader = open()?;
        let header = reader.headers().map_err(|e| fail(e.to_string()))?.clone();
        let col = |name: &str| {
            header
                .iter()
                .position(|h| h == name)
                .ok_or_else(|| fail(format!("no column `{name}`")))
        };
        let t_col = col("t")?;
        let cols = names
            .iter()
            .map(|n| col(n))
            .collect::<Result<Vec<_>, _>>()?;
        // Per column: the current bucket's (min, max) samples, then the closed points.
        type Extremes = Option<((f64, f64), (f64, f64))>;
        let mut open_bucket: Vec<Extremes> = vec![None; cols.len()];
        let mut points: Vec<Vec<(f64, f64)>> = vec![Vec::new(); cols.len()];
        let mut record = csv::StringRecord::new();
        let mut i = 0usize;
        while reader
            .read_record(&mut record)
            .map_err(|e| fail(e.to_string()))?
        {
            let get = |c: usize| record.get(c).and_then(|v| v.parse::<f64>().ok());
            let t = get(t_col).ok_or_else(|| fail(format!("row {}: no time", i + 1)))?;
            for (k, c) in cols.iter().enumerate() {
                let Some(v) = get(*c).filter(|v| v.is_finite()) else {
                    continue;
                };
                let slot = &mut open_bucket[k];
                *slot = Some(match *slot {
                    None => ((t, v), (t, v)),
                    Some((lo, hi)) => (
                        if v < lo.1 { (t, v) } else { lo },
                        if v > hi.1 { (t, v) } else { hi },
                    ),
                });
            }
            if (i + 1).is_multiple_of(bucket) || i + 1 == n {
                for (slot, pts) in open_bucket.iter_mut().zip(points.iter_mut()) {
                    if let Some((lo, hi)) = slot.take() {
                        let (a, b) = if lo.0 <= hi.0 { (lo, hi) } else { (hi, lo) };
                        pts.push(a);
                        if b.0 != a.0 {
                            pts.push(b);
                        }
                    }
                }
            }
            i += 1;
        }
        Ok(ColumnCurves {
            curves: names.iter().cloned().zip(points).collect(),
        })
    }

    /// The decimated points of column `name` (empty when it was not read).
    pub fn get(&self, name: &str) -> &[(f64, f64)] {
        self.curves
            .iter()
            .find(|(n, _)| n == name)
            .map_or(&[], |(_, p)| p.as_slice())
    }
}

/// The columns of `network.csv` that [`network_figure`] draws, for joints 1..=`dof`.
pub fn network_figure_columns(dof: usize) -> Vec<String> {
    let mut out = Vec::new();
    for j in 1..=dof {
        for name in [
            "w1_norm",
            "w2_norm",
            "saturated_fraction",
            "sum_a_w2_sq",
            "dtau_n_weights",
            "dtau_n_inputs",
        ] {
            out.push(format!("{name}{j}"));
        }
    }
    out
}

/// Draws what the networks do along a run from its `network.csv`, one row of panels per joint:
/// the weight norms ‖W1‖ and ‖w2‖, the fraction of saturated hidden neurons (A_i below
/// `threshold` · B_A), Σ A_i w2_i², and the change of τn per step split as in identity (15)
/// into the output-weight (learning) term and the input-driven term.
pub fn network_figure(
    data: &ColumnCurves,
    dof: usize,
    threshold: f64,
    png: &Path,
    title: &str,
) -> Result<(), PlotError> {
    let height = 60 + 380 * dof as u32;
    figure(png, (2200, height), title, (dof, 4), |cells| {
        for j in 0..dof {
            let n = j + 1;
            let get = |name: &str| data.get(&format!("{name}{n}"));
            let s = Series::new;
            // The norms span orders of magnitude over a long run: drawn as log10.
            let log10 = |pts: &[(f64, f64)]| -> Vec<(f64, f64)> {
                pts.iter()
                    .filter(|p| p.1 > 0.0)
                    .map(|&(t, v)| (t, v.log10()))
                    .collect()
            };
            let (w1, w2) = (log10(get("w1_norm")), log10(get("w2_norm")));
            panel(
                &cells[4 * j],
                &format!("Joint {n}: weight norms"),
                "t (s)",
                "log10 of the Frobenius norm",
                &[
                    s(format!("‖W1‖ joint {n}"), ACTUAL, false, &w1),
                    s(format!("‖w2‖ joint {n}"), DESIRED, true, &w2),
                ],
                None,
            )?;
            panel(
                &cells[4 * j + 1],
                &format!("Joint {n}: saturated hidden neurons"),
                "t (s)",
                "fraction",
                &[s(
                    format!("f′ < {threshold} B_A"),
                    TAU,
                    false,
                    get("saturated_fraction"),
                )],
                None,
            )?;
            panel(
                &cells[4 * j + 2],
                &format!("Joint {n}: effective gain factor"),
                "t (s)",
                "Σ A_i w2_i²",
                &[s("Σ A_i w2_i²".into(), TAU_N, false, get("sum_a_w2_sq"))],
                None,
            )?;
            panel(
                &cells[4 * j + 3],
                &format!("Joint {n}: Δτn per step, identity (15)"),
                "t (s)",
                "N·m per step",
                &[
                    s(
                        "input-driven term".into(),
                        DESIRED,
                        false,
                        get("dtau_n_inputs"),
                    ),
                    s(
                        "output-weight term".into(),
                        ACTUAL,
                        false,
                        get("dtau_n_weights"),
                    ),
                ],
                None,
            )?;
        }
        Ok(())
    })
}

#[cfg(test)]
mod column_curve_tests {
    use super::*;

    #[test]
    fn buckets_keep_each_columns_extremes_and_skip_undefined_samples() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("n.csv");
        let mut text = String::from("t,a,b\n0,NaN,1\n");
        // 4999 more rows: more than MAX_BUCKETS, so rows are bucketed in pairs or more.
        for k in 1..5000 {
            let spike = if k == 2345 { 1e6 } else { 0.0 };
            text.push_str(&format!("{k},{},{}\n", k as f64 + spike, -(k as f64)));
        }
        std::fs::write(&path, text).unwrap();
        let c = ColumnCurves::from_csv(&path, &["a".into(), "b".into()]).unwrap();
        let a = c.get("a");
        assert!(a.iter().all(|p| p.1.is_finite()), "NaN left out");
        assert!(a.len() <= 2 * MAX_BUCKETS);
        assert!(
            a.contains(&(2345.0, 2345.0 + 1e6)),
            "a one-row spike survives"
        );
        assert_eq!(c.get("b").first(), Some(&(0.0, 1.0)));
        assert_eq!(c.get("b").last(), Some(&(4999.0, -4999.0)));
        assert!(ColumnCurves::from_csv(&path, &["zz".into()]).is_err());
    }
}
