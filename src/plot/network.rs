//! `network.png`: what the networks do along a run, from `network.csv` ([`ColumnCurves`]).

use std::path::Path;

use super::data::{read_error, Bucketed, Curve};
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
        let fail = read_error(csv);
        let mut input = Bucketed::open(csv)?;
        let col = |name: &str| {
            input
                .header
                .iter()
                .position(|h| h == name)
                .ok_or_else(|| fail(format!("no column `{name}`")))
        };
        let t_col = col("t")?;
        let cols = names
            .iter()
            .map(|n| col(n))
            .collect::<Result<Vec<_>, _>>()?;
        let mut curves: Vec<Curve> = vec![Curve::default(); cols.len()];
        let mut record = csv::StringRecord::new();
        let mut i = 0usize;
        while input
            .reader
            .read_record(&mut record)
            .map_err(|e| fail(e.to_string()))?
        {
            let get = |c: usize| record.get(c).and_then(|v| v.parse::<f64>().ok());
            let t = get(t_col).ok_or_else(|| fail(format!("row {}: no time", i + 1)))?;
            for (c, curve) in cols.iter().zip(curves.iter_mut()) {
                if let Some(v) = get(*c).filter(|v| v.is_finite()) {
                    curve.add(t, v);
                }
            }
            if input.last_in_bucket(i) {
                curves.iter_mut().for_each(Curve::close_bucket);
            }
            i += 1;
        }
        Ok(ColumnCurves {
            curves: names
                .iter()
                .cloned()
                .zip(curves.into_iter().map(|c| c.points))
                .collect(),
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
    use super::super::data::MAX_BUCKETS;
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
