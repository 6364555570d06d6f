//! A run's curves for Fig. 4 and Fig. 5: [`PlotData`] read from `trajectory.csv`, or built
//! while the loop runs by [`PlotRecorder`]; both decimate by min/max buckets.

use std::path::Path;

use super::PlotError;

/// maximum sample, so chattering survives decimation instead of aliasing away.
pub(super) const MAX_BUCKETS: usize = 2000;

/// Decimates one curve by min/max buckets: each bucket keeps its lowest and its highest
/// sample, in time order (one point when they are the same sample).
#[derive(Debug, Clone, Default, PartialEq)]
pub(super) struct Curve {
    /// The points of the closed buckets.
    pub(super) points: Vec<(f64, f64)>,
    /// The open bucket's (lowest, highest) samples, `None` before its first.
    open: Option<((f64, f64), (f64, f64))>,
}

impl Curve {
    /// Adds the sample (t, v) to the open bucket (opening it when it has none yet).
    pub(super) fn add(&mut self, t: f64, v: f64) {
        self.open = Some(match self.open {
            None => ((t, v), (t, v)),
            Some((lo, hi)) => (
                if v < lo.1 { (t, v) } else { lo },
                if v > hi.1 { (t, v) } else { hi },
            ),
        });
    }

    /// Closes the open bucket: its extremes join the points (nothing when it had no sample).
    pub(super) fn close_bucket(&mut self) {
        if let Some((lo, hi)) = self.open.take() {
            let (a, b) = if lo.0 <= hi.0 { (lo, hi) } else { (hi, lo) };
            self.points.push(a);
            if b.0 != a.0 {
                self.points.push(b);
            }
        }
    }
}

/// A CSV opened for min/max-bucket decimation ([`MAX_BUCKETS`]): its header, its number of
/// rows (a first pass counts them) and the rows per bucket; errors as [`PlotError::Read`].
pub(super) struct Bucketed {
    pub(super) reader: csv::Reader<std::fs::File>,
    pub(super) header: Vec<String>,
    /// Rows of the CSV, the header not counted.
    pub(super) rows: usize,
    /// Rows per bucket, at least 1.
    pub(super) bucket: usize,
}

impl Bucketed {
    /// Opens `csv` (two passes: count, then the reader at the first row).
    pub(super) fn open(csv: &Path) -> Result<Self, PlotError> {
        let fail = read_error(csv);
        let rows = csv::Reader::from_path(csv)
            .map_err(|e| fail(e.to_string()))?
            .records()
            .count();
        let bucket = rows.div_ceil(MAX_BUCKETS).max(1);
        let (reader, header) =
            crate::log::csv::open_with_header(csv).map_err(|e| fail(e.to_string()))?;
        Ok(Bucketed {
            reader,
            header,
            rows,
            bucket,
        })
    }

    /// Whether row `i` (from 0) is the last of its bucket (or of the file).
    pub(super) fn last_in_bucket(&self, i: usize) -> bool {
        (i + 1).is_multiple_of(self.bucket) || i + 1 == self.rows
    }
}

/// The [`PlotError::Read`] of `csv` for a reason.
pub(super) fn read_error(csv: &Path) -> impl Fn(String) -> PlotError + '_ {
    move |reason| PlotError::Read {
        path: csv.to_path_buf(),
        reason,
    }
}

/// A run's curves, decimated by min/max buckets, read from its CSV by column name.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PlotData {
    pub(super) dof: usize,
    /// (column name, curve), for every plotted column present in the CSV.
    series: Vec<(String, Curve)>,
    /// (t, e, ė) per joint: each bucket's extreme samples in e and in ė.
    pub(super) phase: Vec<Vec<(f64, f64, f64)>>,
    /// (t, |e|) per joint: each bucket's largest |e| (rad), at the time it occurred.
    pub(super) abs_e: Vec<Vec<(f64, f64)>>,
    pub(super) t_first: f64,
    pub(super) t_last: f64,
}

impl PlotData {
    /// Reads a run's `trajectory.csv` for an arm of `dof` joints (two passes: count, then
    /// bucket). Columns `q_j, q_des_j, tau_j, e_j, de_j` must be there; `tau_c_j`, `tau_n_j`
    /// are drawn when present.
    pub fn from_csv(csv: &Path, dof: usize) -> Result<Self, PlotError> {
        let fail = read_error(csv);
        let mut input = Bucketed::open(csv)?;
        let (header, bucket) = (std::mem::take(&mut input.header), input.bucket);
        let col = |name: &str| header.iter().position(|h| h == name);
        let need = |name: &str| col(name).ok_or_else(|| fail(format!("no column `{name}`")));
        let t_col = need("t")?;
        let mut wanted: Vec<(String, usize)> = Vec::new();
        let mut phase_cols = Vec::with_capacity(dof);
        for j in 1..=dof {
            for prefix in ["q", "q_des", "tau"] {
                let name = format!("{prefix}{j}");
                wanted.push((name.clone(), need(&name)?));
            }
            for prefix in ["tau_c", "tau_n"] {
                let name = format!("{prefix}{j}");
                if let Some(c) = col(&name) {
                    wanted.push((name, c));
                }
            }
            phase_cols.push((need(&format!("e{j}"))?, need(&format!("de{j}"))?));
        }
        let mut data = PlotData {
            dof,
            series: wanted
                .iter()
                .map(|(name, _)| (name.clone(), Curve::default()))
                .collect(),
            phase: vec![Vec::new(); dof],
            abs_e: vec![Vec::new(); dof],
            ..PlotData::default()
        };
        let mut phase_ext: Vec<[Option<(f64, f64, f64)>; 4]> = vec![[None; 4]; dof];
        let mut record = csv::StringRecord::new();
        let mut i = 0usize;
        while input
            .reader
            .read_record(&mut record)
            .map_err(|e| fail(e.to_string()))?
        {
            let get = |c: usize| -> Result<f64, PlotError> {
                record
                    .get(c)
                    .and_then(|v| v.parse::<f64>().ok())
                    .ok_or_else(|| fail(format!("row {}: not a number in column {c}", i + 1)))
            };
            let t = get(t_col)?;
            if i == 0 {
                data.t_first = t;
            }
            data.t_last = t;
            let first_in_bucket = i.is_multiple_of(bucket);
            for ((_, c), (_, curve)) in wanted.iter().zip(data.series.iter_mut()) {
                curve.add(t, get(*c)?);
            }
            for (j, slots) in phase_ext.iter_mut().enumerate() {
                let (e, de) = (get(phase_cols[j].0)?, get(phase_cols[j].1)?);
                let p = (t, e, de);
                if first_in_bucket {
                    *slots = [Some(p); 4];
                } else {
                    let keep = |slot: &mut Option<(f64, f64, f64)>, better: bool| {
                        if better {
                            *slot = Some(p);
                        }
                    };
                    let cur = *slots;
                    keep(&mut slots[0], cur[0].is_some_and(|c| e < c.1));
                    keep(&mut slots[1], cur[1].is_some_and(|c| e > c.1));
                    keep(&mut slots[2], cur[2].is_some_and(|c| de < c.2));
                    keep(&mut slots[3], cur[3].is_some_and(|c| de > c.2));
                }
            }
            if input.last_in_bucket(i) {
                for (_, curve) in data.series.iter_mut() {
                    curve.close_bucket();
                }
                for (j, slots) in phase_ext.iter().enumerate() {
                    if let [Some(lo), Some(hi), ..] = *slots {
                        data.abs_e[j].push(largest_abs_e(lo, hi));
                    }
                    let mut pts: Vec<(f64, f64, f64)> = slots.iter().flatten().copied().collect();
                    pts.sort_by(|x, y| x.0.total_cmp(&y.0));
                    pts.dedup_by(|x, y| x.0 == y.0);
                    data.phase[j].extend(pts);
                }
            }
            i += 1;
        }
        Ok(data)
    }

    pub(super) fn series(&self, name: &str) -> Option<&[(f64, f64)]> {
        self.series
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, c)| c.points.as_slice())
    }
}

/// The bucket's point of largest |e| (t, |e|), from its lowest and its highest e samples
/// (t, e, ė).
fn largest_abs_e(lo: (f64, f64, f64), hi: (f64, f64, f64)) -> (f64, f64) {
    let p = if lo.1.abs() > hi.1.abs() { lo } else { hi };
    (p.0, p.1.abs())
}

/// Where a curve of [`PlotRecorder`] takes its values from.
#[derive(Debug, Clone, Copy)]
enum Source {
    Q,
    QDes,
    Tau,
    Channel(usize),
}

/// Builds a run's [`PlotData`] while the loop runs, from every step, so that the figures need
/// no log on disk (any `log.every`, any `log.trajectory`) and the log is never read back. Its
/// buckets are those [`PlotData::from_csv`] makes of a complete log of `steps` rows (the same
/// curves, sample for sample); memory is bounded by the bucket count, not the duration, and it
/// allocates nothing per step (every curve is reserved for its buckets at creation).
#[derive(Debug)]
pub struct PlotRecorder {
    data: PlotData,
    sources: Vec<(Source, usize)>,
    bucket: u64,
    phase_ext: Vec<[(f64, f64, f64); 4]>,
    i: u64,
    open: bool,
}

impl PlotRecorder {
    /// A recorder for a run of `steps` control steps of an arm of `dof` joints whose
    /// controller has `channels` (`tau_c`, `tau_n` are drawn when present).
    pub fn new(dof: usize, steps: u64, channels: &[&str]) -> Self {
        let bucket = (steps as usize).div_ceil(MAX_BUCKETS).max(1) as u64;
        let buckets = (steps.div_ceil(bucket) as usize).max(1) + 1;
        let channel = |name: &str| channels.iter().position(|c| *c == name);
        let mut sources = Vec::new();
        let mut series = Vec::new();
        for j in 0..dof {
            let mut add = |name: &str, source: Source| {
                sources.push((source, j));
                series.push((
                    format!("{name}{}", j + 1),
                    Curve {
                        points: Vec::with_capacity(2 * buckets),
                        ..Curve::default()
                    },
                ));
            };
            add("q", Source::Q);
            add("q_des", Source::QDes);
            add("tau", Source::Tau);
            for name in ["tau_c", "tau_n"] {
                if let Some(k) = channel(name) {
                    add(name, Source::Channel(k));
                }
            }
        }
        PlotRecorder {
            data: PlotData {
                dof,
                series,
                phase: (0..dof).map(|_| Vec::with_capacity(4 * buckets)).collect(),
                abs_e: (0..dof).map(|_| Vec::with_capacity(buckets)).collect(),
                ..PlotData::default()
            },
            sources,
            bucket,
            phase_ext: vec![[(0.0, 0.0, 0.0); 4]; dof],
            i: 0,
            open: false,
        }
    }

    fn close_bucket(&mut self) {
        for (_, curve) in self.data.series.iter_mut() {
            curve.close_bucket();
        }
        for (j, slots) in self.phase_ext.iter_mut().enumerate() {
            self.data.abs_e[j].push(largest_abs_e(slots[0], slots[1]));
            slots.sort_unstable_by(|x, y| x.0.total_cmp(&y.0));
            let phase = &mut self.data.phase[j];
            for (k, p) in slots.iter().enumerate() {
                if k == 0 || p.0 != slots[k - 1].0 {
                    phase.push(*p);
                }
            }
        }
        self.open = false;
    }

    /// The curves, the last bucket closed.
    pub fn finish(mut self) -> PlotData {
        if self.open {
            self.close_bucket();
        }
        self.data
    }
}

impl crate::sim::Observer for PlotRecorder {
    fn observe(&mut self, step: &crate::sim::Step<'_>) -> Result<(), crate::sim::WriteError> {
        let input = step.input;
        let t = input.t_s;
        if self.i == 0 {
            self.data.t_first = t;
        }
        self.data.t_last = t;
        let first = self.i.is_multiple_of(self.bucket);
        for ((source, j), (_, curve)) in self.sources.iter().zip(self.data.series.iter_mut()) {
            let v = match source {
                // The plant's true angle, as trajectory.csv logs it (the controller may have
                // seen a noisy one).
                Source::Q => step.q_true[*j],
                Source::QDes => input.q_des[*j],
                Source::Tau => step.applied[*j],
                Source::Channel(k) => step.output.channel(*k)[*j],
            };
            curve.add(t, v);
        }
        for (j, slots) in self.phase_ext.iter_mut().enumerate() {
            // The true error, as trajectory.csv logs it (the controller may have seen a
            // noisy one).
            let p = (t, step.e_true(j), step.de_true(j));
            if first {
                *slots = [p; 4];
            } else {
                if p.1 < slots[0].1 {
                    slots[0] = p;
                }
                if p.1 > slots[1].1 {
                    slots[1] = p;
                }
                if p.2 < slots[2].2 {
                    slots[2] = p;
                }
                if p.2 > slots[3].2 {
                    slots[3] = p;
                }
            }
        }
        self.open = true;
        self.i += 1;
        if self.i.is_multiple_of(self.bucket) {
            self.close_bucket();
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimation_keeps_the_extremes_of_a_chattering_signal() {
        // 10 000 rows of a period-2 chatter: a stride would alias it to a constant.
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.csv");
        let header = crate::log::columns(2, crate::control::FEL_CHANNELS);
        let mut w = csv::Writer::from_path(&path).unwrap();
        w.write_record(&header).unwrap();
        for k in 0..10_000 {
            let chatter = if k % 2 == 0 { 100.0 } else { -100.0 };
            let row: Vec<String> = header
                .iter()
                .map(|name| match name.as_str() {
                    "t" => k as f64 * 1e-3,
                    "e1" => chatter * 1e-3,
                    "tau_c1" | "tau1" => chatter,
                    _ => 0.0,
                })
                .map(|v| v.to_string())
                .collect();
            w.write_record(&row).unwrap();
        }
        w.flush().unwrap();
        let data = PlotData::from_csv(&path, 2).unwrap();
        let tc = data.series("tau_c1").unwrap();
        assert!(tc.len() <= 2 * MAX_BUCKETS);
        assert!(tc.iter().filter(|p| p.1 == 100.0).count() >= MAX_BUCKETS - 1);
        assert!(tc.iter().filter(|p| p.1 == -100.0).count() >= MAX_BUCKETS - 1);
        assert!(tc.windows(2).all(|w| w[0].0 < w[1].0), "time order");
        let e = &data.phase[0];
        assert!(e.iter().any(|p| p.1 > 0.0) && e.iter().any(|p| p.1 < 0.0));
        // One |e| point per bucket, each the chatter's 0.1 rad.
        assert_eq!(
            data.abs_e[0].len(),
            10_000usize.div_ceil(10_000usize.div_ceil(MAX_BUCKETS))
        );
        assert!(
            data.abs_e[0].iter().all(|p| p.1 == 0.1),
            "{:?}",
            &data.abs_e[0][..3]
        );
        assert_eq!((data.t_first, data.t_last), (0.0, 9.999));
        assert!(
            PlotData::from_csv(&path, 3).is_err(),
            "a missing joint's columns"
        );
    }
}
