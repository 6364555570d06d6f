//! Sweeps at scale: seeded random search within ranges, deterministic shards of a sweep's
//! points, and the merge of the shards' tables into the table one machine would write.
//!
//! * **Random search** (`--random N --range KEY=LO:HI[:log] … --random-seed S`): N points,
//!   each key drawn uniformly in [LO, HI] (or log-uniformly with `:log` or `--log-scale`),
//!   from one ChaCha8 stream seeded by S, point by point, key by key in the order given. When
//!   LO and HI are both written as integers the key takes whole numbers (LO..=HI). The random
//!   points are crossed with the grid of `--param`/`--values` and `--seeds`, the random keys
//!   outermost; each key is a column of `sweep.csv`.
//! * **Shards** (`--shard K/N`): the points of the whole sweep are numbered in order; shard K
//!   runs the points i with i mod N = K − 1. Its points' folders go where the unsharded sweep
//!   would put them (`OUT/KEY=VALUE,…`); its own table, and `sweep_shard.json` (which shard,
//!   its point numbers, a fingerprint of the sweep's options, and `contents_sha256`, the
//!   SHA-256 of the model file's bytes and of the first point's resolved config), go in
//!   `OUT/shard-K-of-N/`. Shards can run at once on several machines that share `OUT`.
//! * **Merge** (`smfel sweep merge OUT/shard-*-of-N --out OUT`): checks that the shards are
//!   the N shards of one sweep, each once (same options, same contents of the model file and
//!   the config files), and writes `OUT/sweep.csv` with every row in point
//!   order: byte for byte the table of the same sweep run on one machine into `OUT`; and its
//!   heat map when the sweep has one.

use std::path::{Path, PathBuf};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::engine::{self, CellStatus};
use super::sweep::{
    draw_heatmap, heatmap_axes, SweepAxis, SweepError, SweepReport, SweepRow, SWEEP_CSV,
    SWEEP_HEATMAP_PNG,
};
use super::Point;
use crate::config::clip;
use crate::output::OutputDir;
use crate::plot;

/// The most points `--random` may ask for.
pub const MAX_RANDOM_POINTS: usize = 100_000;

/// One key of a random search and its range.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RandomRange {
    /// The dotted key.
    pub param: String,
    /// Lower end (inclusive).
    pub lo: f64,
    /// Upper end (inclusive for whole numbers; the draw is in [lo, hi) otherwise).
    pub hi: f64,
    /// Drawn log-uniformly (both ends > 0).
    pub log: bool,
    /// Whole numbers (both ends written as integers).
    pub integer: bool,
}

/// A seeded random search.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RandomSearch {
    /// Points to draw.
    pub points: usize,
    /// Seed of the draws.
    pub seed: u64,
    /// The keys and their ranges, in draw order.
    pub ranges: Vec<RandomRange>,
}

/// `--range KEY=LO:HI[:log]`, log-uniform also when `log_scale` (`--log-scale`).
pub fn parse_range(spec: &str, log_scale: bool) -> Result<RandomRange, SweepError> {
    let bad = |why: &str| {
        SweepError::Usage(format!(
            "--range `{}`: {why}; write KEY=LO:HI or KEY=LO:HI:log, e.g. nn.alpha=10:1000",
            clip(spec)
        ))
    };
    let (key, range) = spec.split_once('=').ok_or_else(|| bad("no `=`"))?;
    let key = key.trim();
    if key.is_empty() || key.contains(char::is_whitespace) {
        return Err(bad("the key must be a dotted key such as nn.alpha"));
    }
    let parts: Vec<&str> = range.split(':').map(str::trim).collect();
    let (lo, hi, log) = match parts[..] {
        [lo, hi] => (lo, hi, log_scale),
        [lo, hi, "log"] => (lo, hi, true),
        _ => return Err(bad("expected LO:HI")),
    };
    let integer = |s: &str| s.parse::<i64>().is_ok();
    let num = |s: &str| {
        s.parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| bad(&format!("`{}` is not a finite number", clip(s))))
    };
    let (l, h) = (num(lo)?, num(hi)?);
    if l >= h {
        return Err(bad("LO must be below HI"));
    }
    if log && l <= 0.0 {
        return Err(bad("a log-scale range needs LO > 0"));
    }
    Ok(RandomRange {
        param: key.to_string(),
        lo: l,
        hi: h,
        log,
        integer: integer(lo) && integer(hi),
    })
}

impl RandomSearch {
    /// Refuses no points, too many, no ranges, a key given twice.
    pub fn check(&self) -> Result<(), SweepError> {
        if self.points == 0 || self.points > MAX_RANDOM_POINTS {
            return Err(SweepError::Usage(format!(
                "--random {} must be between 1 and {MAX_RANDOM_POINTS} points",
                self.points
            )));
        }
        if self.ranges.is_empty() {
            return Err(SweepError::Usage(
                "--random needs at least one --range KEY=LO:HI".into(),
            ));
        }
        Ok(())
    }

    /// The point `r` (0-based) of [`points`](Self::points), drawn alone: the stream is
    /// sought to its first draw (each draw takes two 32-bit words of the stream).
    pub fn point(&self, r: usize) -> Vec<(String, String)> {
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        rng.set_word_pos(r as u128 * self.ranges.len() as u128 * 2);
        self.ranges
            .iter()
            .map(|range| (range.param.clone(), range.draw(rng.gen::<f64>())))
            .collect()
    }

    /// The points, each key with its value as `--set` takes it, in range order.
    pub fn points(&self) -> Vec<Vec<(String, String)>> {
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        (0..self.points)
            .map(|_| {
                self.ranges
                    .iter()
                    .map(|r| (r.param.clone(), r.draw(rng.gen::<f64>())))
                    .collect()
            })
            .collect()
    }
}

impl RandomRange {
    /// The value at `u` in [0, 1) of the range, as text.
    fn draw(&self, u: f64) -> String {
        let (lo, hi) = (self.lo, self.hi);
        if self.integer {
            let v = if self.log {
                // Log-uniform over [lo, hi + 1), floored: every whole number in range reachable.
                (lo.ln() + u * ((hi + 1.0).ln() - lo.ln())).exp().floor()
            } else {
                lo + (u * (hi - lo + 1.0)).floor()
            };
            return format!("{}", v.clamp(lo, hi) as i64);
        }
        let v = if self.log {
            (lo.ln() + u * (hi.ln() - lo.ln())).exp()
        } else {
            lo + u * (hi - lo)
        };
        ryu::Buffer::new().format(v.clamp(lo, hi)).to_string()
    }
}

/// `--shard K/N`: shard K (1-based) of N.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// Which shard, 1..=n.
    pub k: usize,
    /// How many.
    pub n: usize,
}

/// The most shards.
pub const MAX_SHARDS: usize = 100_000;

impl Shard {
    /// Parses `K/N`.
    pub fn parse(spec: &str) -> Result<Self, SweepError> {
        let bad = || {
            SweepError::Usage(format!(
                "--shard `{}` must be K/N with 1 <= K <= N <= {MAX_SHARDS}, e.g. 2/4",
                clip(spec)
            ))
        };
        let (k, n) = spec.split_once('/').ok_or_else(bad)?;
        let (k, n) = (
            k.trim().parse::<usize>().map_err(|_| bad())?,
            n.trim().parse::<usize>().map_err(|_| bad())?,
        );
        if k == 0 || k > n || n > MAX_SHARDS {
            return Err(bad());
        }
        Ok(Shard { k, n })
    }

    /// Whether point `i` (0-based, in sweep order) is this shard's.
    pub fn owns(&self, i: usize) -> bool {
        i % self.n == self.k - 1
    }

    /// The folder of this shard's table in the sweep folder.
    pub fn folder_name(&self) -> String {
        format!("shard-{}-of-{}", self.k, self.n)
    }
}

/// The shard's description, `sweep_shard.json` beside its table.
pub const SHARD_JSON: &str = "sweep_shard.json";

/// What `sweep_shard.json` holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ShardInfo {
    /// Which shard.
    pub shard: Shard,
    /// Points of the whole sweep.
    pub total_points: usize,
    /// The numbers (0-based, sweep order) of this shard's points, in the order of its rows.
    pub points: Vec<usize>,
    /// What identifies the sweep: model, config, overrides, keys and values, plant.
    pub fingerprint: String,
    /// The sweep's grid axes (for the merged heat map).
    pub axes: Vec<(String, Vec<String>)>,
    /// Whether the sweep has random keys (then no heat map).
    pub random: bool,
    /// Whether `sweep.csv` has one column per key.
    pub key_columns: bool,
    /// The sweep folder (the merged table's folder cells are relative to it).
    pub out_dir: PathBuf,
    /// SHA-256 (hex) of what the paths in `fingerprint` held when the shard ran: the model
    /// file's bytes and the resolved config of the sweep's first point (defaults, preset,
    /// `--config`, `--set`); absent in shards written before it was recorded.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contents_sha256: Option<String>,
}

/// The shard tables read for a merge, in shard order.
#[derive(Debug)]
pub struct Shards {
    /// Each shard's description and the lines of its table after the header.
    pub parts: Vec<(ShardInfo, Vec<String>)>,
    /// The header line.
    pub header: String,
}

/// Reads the shard folders `dirs` and checks they are the N shards of one sweep, each once.
pub fn read_shards(dirs: &[PathBuf]) -> Result<Shards, SweepError> {
    if dirs.is_empty() {
        return Err(SweepError::Usage(
            "sweep merge needs the shard folders, e.g. out/sweep/shard-*-of-4".into(),
        ));
    }
    let mut parts: Vec<(ShardInfo, Vec<String>)> = Vec::new();
    let mut header: Option<String> = None;
    for dir in dirs {
        let json = dir.join(SHARD_JSON);
        let text = std::fs::read_to_string(&json).map_err(|e| {
            SweepError::Usage(format!(
                "{}: {e} (is {} a shard folder of `smfel sweep --shard`?)",
                json.display(),
                dir.display()
            ))
        })?;
        let info: ShardInfo = serde_json::from_str(&text).map_err(|e| {
            SweepError::Usage(format!("{}: not a shard description: {e}", json.display()))
        })?;
        if let Some((param, _)) = info.axes.iter().find(|(_, values)| values.is_empty()) {
            return Err(SweepError::Usage(format!(
                "{}: not a shard description: the key `{}` has no values",
                json.display(),
                clip(param)
            )));
        }
        let csv = dir.join(SWEEP_CSV);
        let table = std::fs::read_to_string(&csv)
            .map_err(|e| SweepError::Usage(format!("{}: {e}", csv.display())))?;
        // A shard that was interrupted is rerun, not merged: its table would describe points
        // that never finished (the merged table promises the whole sweep).
        let read =
            read_rows(&table).map_err(|e| SweepError::Usage(format!("{}: {e}", csv.display())))?;
        if let Some(row) = read
            .iter()
            .find(|r| matches!(r.status, CellStatus::Interrupted | CellStatus::Skipped))
        {
            return Err(SweepError::Usage(format!(
                "{}: point {} was interrupted: rerun the shard (--shard {}/{} --force) before \
                 merging",
                csv.display(),
                clip(&row.folder),
                info.shard.k,
                info.shard.n
            )));
        }
        let mut lines = split_records(&table).into_iter();
        let head = lines
            .next()
            .ok_or_else(|| SweepError::Usage(format!("{}: empty table", csv.display())))?;
        let rows: Vec<String> = lines.collect();
        if rows.len() != info.points.len() {
            return Err(SweepError::Usage(format!(
                "{}: {} rows, but {} lists {} points (an unfinished shard?)",
                csv.display(),
                rows.len(),
                json.display(),
                info.points.len()
            )));
        }
        if let Some((first, _)) = parts.first() {
            if first.contents_sha256 != info.contents_sha256 {
                return Err(SweepError::Usage(format!(
                    "{} and {} are shards of different sweeps: the same paths held another \
                     model file or config when they ran (their contents_sha256 differ); \
                     rerun the shards with one model and config",
                    dirs[0].join(SHARD_JSON).display(),
                    json.display()
                )));
            }
            if first.fingerprint != info.fingerprint || first.shard.n != info.shard.n {
                return Err(SweepError::Usage(format!(
                    "{} and {} are shards of different sweeps (model, config, keys, values or \
                     shard count differ)",
                    dirs[0].display(),
                    dir.display()
                )));
            }
        }
        match &header {
            None => header = Some(head),
            Some(h) if *h == head => {}
            Some(_) => {
                return Err(SweepError::Usage(format!(
                    "{}: its header differs from {}'s",
                    csv.display(),
                    dirs[0].display()
                )))
            }
        }
        if parts.iter().any(|(p, _)| p.shard.k == info.shard.k) {
            return Err(SweepError::Usage(format!(
                "shard {}/{} is given twice ({})",
                info.shard.k,
                info.shard.n,
                dir.display()
            )));
        }
        parts.push((info, rows));
    }
    let n = parts[0].0.shard.n;
    if parts.len() != n {
        let mut missing: Vec<String> = (1..=n)
            .filter(|k| !parts.iter().any(|(p, _)| p.shard.k == *k))
            .map(|k| format!("{k}/{n}"))
            .collect();
        missing.truncate(10);
        return Err(SweepError::Usage(format!(
            "{} of {n} shards given; missing {}",
            parts.len(),
            missing.join(", ")
        )));
    }
    parts.sort_by_key(|(p, _)| p.shard.k);
    Ok(Shards {
        parts,
        header: header.unwrap_or_default(),
    })
}

/// The records of a CSV text, each with its line end, quoted newlines kept inside a record.
fn split_records(text: &str) -> Vec<String> {
    let mut records = Vec::new();
    let (mut start, mut quoted) = (0, false);
    for (i, c) in text.char_indices() {
        match c {
            '"' => quoted = !quoted,
            '\n' if !quoted => {
                records.push(text[start..=i].to_string());
                start = i + 1;
            }
            _ => {}
        }
    }
    if start < text.len() {
        records.push(text[start..].to_string());
    }
    records
}

impl Shards {
    /// The merged table: the header, then every row in point order.
    pub fn merged(&self) -> Result<String, SweepError> {
        let total = self.parts[0].0.total_points;
        // The shards' own points bound the table; a corrupt `total_points` is refused, not
        // allocated.
        let listed: usize = self.parts.iter().map(|(info, _)| info.points.len()).sum();
        if total != listed {
            return Err(SweepError::Usage(format!(
                "the shards list {listed} points in all, but their sweep_shard.json says \
                 total_points = {total}"
            )));
        }
        let mut rows: Vec<Option<&str>> = vec![None; total];
        for (info, lines) in &self.parts {
            for (&i, line) in info.points.iter().zip(lines) {
                let slot = rows.get_mut(i).ok_or_else(|| {
                    SweepError::Usage(format!(
                        "shard {}/{}: point {i} of {total}",
                        info.shard.k, info.shard.n
                    ))
                })?;
                if slot.is_some() {
                    return Err(SweepError::Usage(format!("point {i} is in two shards")));
                }
                *slot = Some(line);
            }
        }
        let mut text = self.header.clone();
        for (i, row) in rows.iter().enumerate() {
            text += row.ok_or_else(|| SweepError::Usage(format!("point {i} is in no shard")))?;
        }
        Ok(text)
    }
}

/// The axes of a shard description as sweep axes.
pub fn axes_of(info: &ShardInfo) -> Vec<SweepAxis> {
    info.axes
        .iter()
        .map(|(p, v)| SweepAxis {
            param: p.clone(),
            values: v.clone(),
        })
        .collect()
}

/// Where a point's folder name is joined: the sweep folder.
pub fn check_out_dir(info: &ShardInfo, out: &Path) -> Result<(), SweepError> {
    if info.out_dir != out {
        return Err(SweepError::Usage(format!(
            "the shards wrote their points into {}, not {}: merge with --out {}",
            info.out_dir.display(),
            out.display(),
            info.out_dir.display()
        )));
    }
    Ok(())
}

/// Joins the tables of the shards in `dirs` (`OUT/shard-K-of-N`) into `out/sweep.csv`, rows in
/// point order, and draws the heat map when the sweep has one: the files one machine running
/// the whole sweep into `out` would have written. `out` must be the shards' sweep folder.
pub fn merge(dirs: &[PathBuf], out: &Path, force: bool) -> Result<SweepReport, SweepError> {
    // Exclusively, before the shards are read: not while a shard (or a sweep) still writes
    // into the sweep folder. A folder that does not exist yet is not created for a refusal.
    let early = if out.is_dir() {
        Some(crate::output::lock_study(out, None)?)
    } else {
        None
    };
    let shards = read_shards(dirs)?;
    let info = &shards.parts[0].0;
    check_out_dir(info, out)?;
    let _study = match early {
        Some(lock) => lock,
        None => crate::output::lock_study(out, None)?,
    };
    let text = shards.merged()?;
    let axes = axes_of(info);
    let heatmap = if info.random {
        None
    } else {
        heatmap_axes(&axes)
    };
    if heatmap.is_some() {
        plot::ensure_font()?;
    }
    let mut dir = OutputDir::open(
        out,
        &[SWEEP_CSV, super::sweep::SWEEP_LONG_CSV, SWEEP_HEATMAP_PNG],
        force,
    )?;
    let csv_path = engine::write_text(&mut dir, SWEEP_CSV, text.as_bytes())?;
    let rows =
        read_rows(&text).map_err(|e| SweepError::Usage(format!("{}: {e}", csv_path.display())))?;
    let grid_keys: Vec<String> = if info.key_columns {
        rows.first()
            .map(|r| r.point.iter().map(|(k, _)| k.clone()).collect())
            .unwrap_or_default()
    } else {
        Vec::new()
    };
    let dof = rows.iter().map(|r| r.rms_e_rad.len()).max().unwrap_or(0);
    super::sweep::write_long_table(&mut dir, &grid_keys, &rows, dof)?;
    let heatmap = heatmap.map(|axes_ab| {
        dir.draw(SWEEP_HEATMAP_PNG, |png| {
            draw_heatmap(png, &axes, axes_ab, &rows)
        })
    });
    dir.finish()?;
    let interrupted = rows.iter().any(|r| r.status == CellStatus::Interrupted);
    Ok(SweepReport {
        rows,
        csv: csv_path,
        interrupted,
        failures: Vec::new(),
        heatmap,
    })
}

/// The rows of a `sweep.csv` text, as far as the heat map and the printed table need them.
fn read_rows(text: &str) -> Result<Vec<SweepRow>, String> {
    let mut reader = csv::Reader::from_reader(text.as_bytes());
    let header = reader.headers().map_err(|e| e.to_string())?.clone();
    let col = |name: &str| header.iter().position(|h| h == name);
    let joints = |prefix: &str, suffix: &str| -> Vec<usize> {
        (1..)
            .map_while(|j| col(&format!("{prefix}{j}{suffix}")))
            .collect()
    };
    let (rms, share, pd, elim) = (
        joints("rms_e", "_rad"),
        joints("tau_c_share", ""),
        joints("pd_rms_e", "_rad"),
        joints("tau_c_eliminated_from", "_s"),
    );
    let (param, value, status, rows_col, folder, error) = (
        col("param"),
        col("value"),
        col("status"),
        col("rows"),
        col("folder"),
        col("error"),
    );
    // A grid's keys have a column each, between `value` and `status`: the point is read from
    // them, each value whole (the `;`-joined `value` cell is only their rendering).
    let keys: Vec<usize> = match (value, status) {
        (Some(v), Some(s)) if s > v + 1 => (v + 1..s).collect(),
        _ => Vec::new(),
    };
    let mut out = Vec::new();
    for record in reader.records() {
        let r = record.map_err(|e| e.to_string())?;
        let get = |c: Option<usize>| c.and_then(|c| r.get(c)).unwrap_or("").to_string();
        let nums = |cols: &[usize]| -> Vec<Option<f64>> {
            cols.iter()
                .map(|&c| {
                    // No value: `NaN`, or empty as older shards wrote it.
                    r.get(c)
                        .and_then(|v| engine::parse_number_cell(v).ok().flatten())
                })
                .collect()
        };
        let (p, v) = (get(param), get(value));
        let point: Point = if keys.is_empty() {
            vec![(p.clone(), v.clone())]
        } else {
            keys.iter()
                .map(|&c| (header[c].to_string(), get(Some(c))))
                .collect()
        };
        let state = get(status);
        out.push(SweepRow {
            point,
            param: p,
            value: v,
            status: CellStatus::parse(&state)
                .ok_or_else(|| format!("unknown status `{}`", clip(&state)))?,
            rows: get(rows_col).parse().unwrap_or(0),
            rms_e_rad: nums(&rms),
            tau_c_share: nums(&share),
            tau_c_eliminated_from_s: nums(&elim),
            hitting_time_s: Vec::new(),
            condition_11_holds: Vec::new(),
            pd_rms_e_rad: nums(&pd),
            folder: get(folder),
            error: get(error),
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_parse_and_refuse_clearly() {
        let r = parse_range("nn.alpha=10:1000", false).unwrap();
        assert_eq!((r.lo, r.hi, r.log, r.integer), (10.0, 1000.0, false, true));
        let r = parse_range("nn.init_range=0.1:2:log", false).unwrap();
        assert!(r.log && !r.integer);
        assert!(parse_range("nn.alpha=1:10", true).unwrap().log);
        for bad in [
            "nn.alpha",
            "nn.alpha=5",
            "nn.alpha=10:1",
            "=1:2",
            "a=0:1:log",
            "a=x:2",
        ] {
            assert!(parse_range(bad, false).is_err(), "{bad}");
        }
        assert!(
            parse_range("a=0:1", true).is_err(),
            "log scale needs LO > 0"
        );
    }

    #[test]
    fn random_points_are_within_their_ranges_and_repeat_per_seed() {
        let search = |seed| RandomSearch {
            points: 200,
            seed,
            ranges: vec![
                parse_range("nn.alpha=10:1000:log", false).unwrap(),
                parse_range("nn.hidden=2:9", false).unwrap(),
                parse_range("nn.delta=0.01:0.1", false).unwrap(),
            ],
        };
        let a = search(7).points();
        assert_eq!(a, search(7).points());
        // Each point drawn alone (the stream sought to it) is the same point.
        for r in [0, 1, 2, 63, 100, 199] {
            assert_eq!(search(7).point(r), a[r], "point {r}");
        }
        assert_ne!(a, search(8).points());
        let mut hidden_seen = [false; 10];
        for p in &a {
            let alpha: f64 = p[0].1.parse().unwrap();
            assert!((10.0..=1000.0).contains(&alpha), "{alpha}");
            let hidden: usize = p[1].1.parse().unwrap();
            assert!((2..=9).contains(&hidden), "{hidden}");
            hidden_seen[hidden] = true;
            let delta: f64 = p[2].1.parse().unwrap();
            assert!((0.01..=0.1).contains(&delta), "{delta}");
        }
        assert!(
            hidden_seen[2..=9].iter().all(|&s| s),
            "every whole number is drawn"
        );
        // Log-uniform: about half of the draws below the geometric mean 100.
        let below = a
            .iter()
            .filter(|p| p[0].1.parse::<f64>().unwrap() < 100.0)
            .count();
        assert!((70..=130).contains(&below), "{below} of 200 below 100");
    }

    #[test]
    fn shards_split_the_points_round_robin() {
        let s = Shard::parse("2/4").unwrap();
        let mine: Vec<usize> = (0..10).filter(|&i| s.owns(i)).collect();
        assert_eq!(mine, [1, 5, 9]);
        let mut all: Vec<usize> = (1..=4)
            .flat_map(|k| (0..10).filter(move |&i| Shard { k, n: 4 }.owns(i)))
            .collect();
        all.sort();
        assert_eq!(all, (0..10).collect::<Vec<_>>());
        for bad in ["0/4", "5/4", "4", "a/b", "1/0", "-1/2"] {
            assert!(Shard::parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn records_keep_quoted_newlines() {
        let text = "a,b\n1,\"x\ny\"\n2,z\n";
        assert_eq!(split_records(text), ["a,b\n", "1,\"x\ny\"\n", "2,z\n"]);
    }

    /// The table of `rows` as `sweep.csv` writes it (`keys`: a grid's key columns).
    fn table(keys: &[String], rows: &[SweepRow]) -> String {
        let mut w = csv::Writer::from_writer(Vec::new());
        w.write_record(super::super::sweep_columns(keys, 0))
            .unwrap();
        for r in rows {
            w.write_record(r.cells(!keys.is_empty(), 0)).unwrap();
        }
        String::from_utf8(w.into_inner().unwrap()).unwrap()
    }

    #[test]
    fn a_value_with_a_semicolon_reads_back_whole() {
        let pair = |k: &str, v: &str| (k.to_string(), v.to_string());
        let grid = vec![pair("a.b", "1;2"), pair("c", "x;y;z")];
        let single = vec![pair("a.b", "p;q")];
        let folder = Path::new("f");
        let keys = vec!["a.b".to_string(), "c".to_string()];
        let rows = read_rows(&table(
            &keys,
            &[SweepRow::failed(&grid, folder, "e".into())],
        ))
        .unwrap();
        assert_eq!(rows[0].point, grid);
        assert_eq!(
            rows[0].value, "1;2;x;y;z",
            "the value cell only renders the point"
        );
        assert_eq!(rows[0].status, CellStatus::Failed);
        let rows = read_rows(&table(
            &[],
            &[SweepRow::failed(&single, folder, "e".into())],
        ))
        .unwrap();
        assert_eq!(rows[0].point, single);
    }
}
