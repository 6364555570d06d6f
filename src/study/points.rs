//! The points of a sweep: the grid of its keys (the first key outermost), `--seeds`, the
//! random points crossed with the grid, the checks that no point runs twice, and each point's
//! folder name.
//!
//! A point is structured: a list of (key, value) pairs, the value as given (as `--set` takes
//! it, parsed by [`set_value`]). The `;`-joined `param` and `value` cells of `sweep.csv` are
//! only its rendering; the per-key columns hold each value whole, so a value with a `;` reads
//! back as it was given.

use std::collections::{HashMap, HashSet};

use super::scale::RandomSearch;
use super::sweep::{SweepError, SweepOptions, SEED_KEY};
use crate::config::clip;
use crate::config::layers::set_value;

/// A point of a sweep: each key with its value as given, in axis order.
pub type Point = Vec<(String, String)>;

/// One key of a sweep and its values.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepAxis {
    /// The dotted key, e.g. `nn.alpha`.
    pub param: String,
    /// Its values, as `--set` would take them.
    pub values: Vec<String>,
}

/// The `param` and `value` cells of a point: the keys and the values joined by `;`.
pub(super) fn param_and_value(point: &[(String, String)]) -> (String, String) {
    let join = |f: fn(&(String, String)) -> &str| point.iter().map(f).collect::<Vec<_>>().join(";");
    (join(|p| p.0.as_str()), join(|p| p.1.as_str()))
}

/// The longest folder name taken from a point (bytes; file systems allow 255).
pub(super) const MAX_FOLDER_NAME: usize = 200;

fn folder_name(param: &str, value: &str) -> String {
    point_folder_name(&[(param.to_string(), value.to_string())])
}

/// The sanitized `KEY=VALUE` parts of a point, joined by `,`.
fn point_folder_name(point: &[(String, String)]) -> String {
    let sanitize = |part: String| -> String {
        part.chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || "=.-_".contains(c) {
                    c
                } else {
                    '_'
                }
            })
            .collect()
    };
    point
        .iter()
        .map(|(k, v)| sanitize(format!("{k}={v}")))
        .collect::<Vec<_>>()
        .join(",")
        .chars()
        .take(MAX_FOLDER_NAME)
        .collect()
}

/// One folder name per value, no two alike (also on a case-insensitive file system): the
/// sanitized `PARAM=VALUE` when no other value gives the same name, else, for the second and
/// later values in value order, that name with `-2`, `-3`, … (skipping any other value's name).
pub fn folder_names(param: &str, values: &[String]) -> Vec<String> {
    unique_names(values.iter().map(|v| folder_name(param, v)).collect())
}

/// One folder name per point of a grid, as [`folder_names`] does for one key: the sanitized
/// `KEY=VALUE` parts joined by `,`, with `-2`, `-3`, … on later points that give the same name.
pub fn point_folder_names(points: &[Point]) -> Vec<String> {
    unique_names(points.iter().map(|p| point_folder_name(p)).collect())
}

fn unique_names(bases: Vec<String>) -> Vec<String> {
    let key = |name: &str| name.to_lowercase();
    let all: HashSet<String> = bases.iter().map(|b| key(b)).collect();
    let mut taken = HashSet::new();
    bases
        .iter()
        .map(|base| {
            if taken.insert(key(base)) {
                return base.clone();
            }
            (2u64..)
                .map(|k| format!("{base}-{k}"))
                .find(|name| !all.contains(&key(name)) && taken.insert(key(name)))
                .expect("an unused suffix exists")
        })
        .collect()
}

/// Refuses two values that are the same TOML value, naming both.
pub(super) fn refuse_duplicates(param: &str, values: &[String]) -> Result<(), SweepError> {
    let mut seen: HashMap<String, &str> = HashMap::new();
    for value in values {
        let parsed = set_value(value).to_string();
        if let Some(first) = seen.get(&parsed) {
            return Err(SweepError::Duplicate {
                param: param.to_string(),
                first: clip(first),
                second: clip(value),
                parsed: clip(&parsed),
            });
        }
        seen.insert(parsed, value);
    }
    Ok(())
}

/// Every point of the grid, the first axis outermost: each key with its value, in axis order.
pub fn grid_points(axes: &[SweepAxis]) -> Vec<Point> {
    let mut points = vec![Vec::new()];
    for axis in axes {
        points = points
            .into_iter()
            .flat_map(|point: Point| {
                axis.values.iter().map(move |v| {
                    let mut next = point.clone();
                    next.push((axis.param.clone(), v.clone()));
                    next
                })
            })
            .collect();
    }
    points
}

/// The values of `--seeds`: an inclusive range `A..B` (`1..5`) or a comma-separated list of
/// non-negative integers.
pub fn seed_values(spec: &str) -> Result<Vec<String>, SweepError> {
    let bad = || {
        SweepError::Usage(format!(
            "--seeds `{}` must be a range such as 1..5 or a list such as 1,2,3",
            clip(spec)
        ))
    };
    let int = |s: &str| {
        let seed = s.trim().parse::<u64>().map_err(|_| bad())?;
        // nn.seed is a TOML integer: a seed above i64::MAX would fail every run later.
        if seed > MAX_SEED {
            return Err(SweepError::Usage(format!(
                "--seeds: seed {seed} is above {MAX_SEED} (2^63 - 1), the largest nn.seed"
            )));
        }
        Ok(seed)
    };
    let seeds: Vec<u64> = match spec.split_once("..") {
        Some((a, b)) => {
            let (a, b) = (int(a)?, int(b.strip_prefix('=').unwrap_or(b))?);
            if a > b || b - a >= MAX_SEEDS {
                return Err(bad());
            }
            (a..=b).collect()
        }
        None => spec.split(',').map(int).collect::<Result<_, _>>()?,
    };
    Ok(seeds.iter().map(u64::to_string).collect())
}

/// The largest seed (`nn.seed` is a TOML integer, at most 2^63 - 1).
pub const MAX_SEED: u64 = i64::MAX as u64;

/// The most seeds a `--seeds` range may give (a typo such as `1..50000` is refused).
const MAX_SEEDS: u64 = 10_000;

/// Refuses an empty or malformed axis, a key given twice, and a key inside another (`nn` and
/// `nn.alpha`): the same point would run twice.
pub(super) fn check_axes(axes: &[SweepAxis]) -> Result<(), SweepError> {
    if axes.is_empty() {
        return Err(SweepError::Usage("--param needs at least one key".into()));
    }
    for (i, axis) in axes.iter().enumerate() {
        if axis.values.is_empty() {
            return Err(SweepError::Usage(format!(
                "--values of {} needs at least one value",
                clip(&axis.param)
            )));
        }
        if axis.param.is_empty() || axis.param.contains('=') {
            return Err(SweepError::Usage(format!(
                "--param `{}` must be a dotted key such as nn.alpha",
                clip(&axis.param)
            )));
        }
        for other in &axes[..i] {
            let (a, b) = (&other.param, &axis.param);
            let inside = |x: &str, y: &str| x.starts_with(&format!("{y}."));
            if a == b || inside(a, b) || inside(b, a) {
                return Err(SweepError::Usage(format!(
                    "--param {} and --param {} set the same key; give each key once (--seeds \
                     is the key {SEED_KEY})",
                    clip(a),
                    clip(b)
                )));
            }
        }
        refuse_duplicates(&axis.param, &axis.values)?;
    }
    Ok(())
}

/// The point as `KEY=VALUE` parts, for messages (one key: its value alone, as before grids).
pub(super) fn point_label(point: &[(String, String)]) -> String {
    match point {
        [(_, v)] => v.clone(),
        _ => point
            .iter()
            .map(|(k, v)| format!("{k}={v}"))
            .collect::<Vec<_>>()
            .join(","),
    }
}

/// How many points the sweep has, from the number of values of each key (and of random
/// points) without enumerating them; `None` when it would not fit in a `u64`.
pub fn point_count(opts: &SweepOptions) -> Option<u64> {
    let grid = opts
        .axes
        .iter()
        .try_fold(1u64, |n, a| n.checked_mul(a.values.len() as u64))?;
    match &opts.random {
        Some(r) => grid.checked_mul(r.points as u64),
        None => Some(grid),
    }
}

/// Every point of the sweep in order: the random points (if any) crossed with the grid.
pub fn sweep_points(opts: &SweepOptions) -> Result<Vec<Point>, SweepError> {
    check_keys(opts)?;
    let grid = grid_points(&opts.axes);
    let Some(random) = &opts.random else {
        return Ok(grid);
    };
    Ok(random
        .points()
        .into_iter()
        .flat_map(|r| {
            grid.iter().map(move |g| {
                let mut p = r.clone();
                p.extend(g.iter().cloned());
                p
            })
        })
        .collect())
}

/// Refuses the sweep's keys as [`sweep_points`] does: an empty or malformed axis, a key given
/// twice (among the axes and the random ranges), a malformed random search.
fn check_keys(opts: &SweepOptions) -> Result<(), SweepError> {
    let Some(random) = &opts.random else {
        return check_axes(&opts.axes);
    };
    random.check()?;
    if !opts.axes.is_empty() {
        check_axes(&opts.axes)?;
    }
    let keys: Vec<&str> = random
        .ranges
        .iter()
        .map(|r| r.param.as_str())
        .chain(opts.axes.iter().map(|a| a.param.as_str()))
        .collect();
    for (i, a) in keys.iter().enumerate() {
        for b in &keys[..i] {
            let inside = |x: &str, y: &str| x.starts_with(&format!("{y}."));
            if a == b || inside(a, b) || inside(b, a) {
                return Err(SweepError::Usage(format!(
                    "--range/--param {} and {} set the same key; give each key once (--seeds \
                     is the key {SEED_KEY})",
                    clip(b),
                    clip(a)
                )));
            }
        }
    }
    Ok(())
}

/// The points of a sweep without listing them: point `i` (in [`sweep_points`] order) and its
/// folder name (as [`point_folder_names`] names it among all the points) are computed from
/// `i` alone, so a sweep's memory does not grow with its grid.
///
/// A grid point is `i` written in the mixed radix of the axes' lengths (the last axis
/// fastest); a random point is drawn alone ([`RandomSearch::point`]). The folder names that
/// need a `-2`, `-3`, … suffix are found once, when the points are made, and kept (they are
/// few): for a grid whose keys' values each give a name part of their own (and whose names
/// are not cut), no name can repeat and nothing is kept or listed; otherwise every point's
/// name is made once, to find the repeats.
#[derive(Debug, Clone)]
pub struct SweepPoints {
    axes: Vec<SweepAxis>,
    random: Option<RandomSearch>,
    grid_len: usize,
    len: usize,
    /// The folder names that are not the point's own sanitized name, by point index.
    renamed: HashMap<usize, String>,
}

impl SweepPoints {
    /// The points of `opts`, its keys checked as [`sweep_points`] checks them; refused when
    /// they are more than a `usize` counts.
    pub fn new(opts: &SweepOptions) -> Result<Self, SweepError> {
        check_keys(opts)?;
        let too_many = || SweepError::Usage("the sweep has more points than can be counted".into());
        let grid_len = opts
            .axes
            .iter()
            .try_fold(1usize, |n, a| n.checked_mul(a.values.len()))
            .ok_or_else(too_many)?;
        let len = match &opts.random {
            Some(r) => grid_len.checked_mul(r.points).ok_or_else(too_many)?,
            None => grid_len,
        };
        let mut points = SweepPoints {
            axes: opts.axes.clone(),
            random: opts.random.clone(),
            grid_len,
            len,
            renamed: HashMap::new(),
        };
        if points.random.is_some() || !points.distinct_by_parts() {
            points.renamed = points.repeated_names();
        }
        Ok(points)
    }

    /// How many points.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The keys of every point, in order (the random keys first).
    pub fn keys(&self) -> Vec<String> {
        let random = self.random.iter().flat_map(|r| &r.ranges).map(|r| &r.param);
        random
            .chain(self.axes.iter().map(|a| &a.param))
            .cloned()
            .collect()
    }

    /// Point `i` (0-based, below [`len`](Self::len)).
    pub fn point(&self, i: usize) -> Point {
        let (r, mut g) = (i / self.grid_len.max(1), i % self.grid_len.max(1));
        let mut point = match &self.random {
            Some(random) => random.point(r),
            None => Vec::with_capacity(self.axes.len()),
        };
        let at = point.len();
        for axis in self.axes.iter().rev() {
            let n = axis.values.len();
            point.insert(at, (axis.param.clone(), axis.values[g % n].clone()));
            g /= n;
        }
        point
    }

    /// The folder name of point `i`: its [`point_folder_names`] name among all the points.
    pub fn folder_name(&self, i: usize) -> String {
        match self.renamed.get(&i) {
            Some(name) => name.clone(),
            None => point_folder_name(&self.point(i)),
        }
    }

    /// The points in order.
    pub fn iter(&self) -> impl Iterator<Item = Point> + '_ {
        (0..self.len).map(|i| self.point(i))
    }

    /// Whether no two grid points can give one folder name: on every axis no two values give
    /// the same name part (ignoring case), and no name is long enough to be cut.
    fn distinct_by_parts(&self) -> bool {
        // The commas between the parts, then each axis's longest part.
        let mut longest = self.axes.len().saturating_sub(1);
        for axis in &self.axes {
            let mut parts = HashSet::new();
            let mut widest = 0;
            for v in &axis.values {
                let part = point_folder_name(&[(axis.param.clone(), v.clone())]);
                widest = widest.max(part.len());
                if part.len() >= MAX_FOLDER_NAME || !parts.insert(part.to_lowercase()) {
                    return false;
                }
            }
            longest += widest;
        }
        longest <= MAX_FOLDER_NAME
    }

    /// The names [`unique_names`] gives the points whose own name an earlier point took, made
    /// without listing the names: a point keeps its own name unless an earlier point has it
    /// (ignoring case); then it takes the first `-2`, `-3`, … that is no point's own name and
    /// no earlier point's suffixed name.
    fn repeated_names(&self) -> HashMap<usize, String> {
        let key = |name: &str| name.to_lowercase();
        let mut all = HashSet::new();
        let mut repeats = Vec::new();
        for i in 0..self.len {
            if !all.insert(key(&point_folder_name(&self.point(i)))) {
                repeats.push(i);
            }
        }
        let mut suffixed = HashSet::new();
        let mut renamed = HashMap::new();
        for i in repeats {
            let base = point_folder_name(&self.point(i));
            let mut k = 2u64;
            let name = loop {
                let name = format!("{base}-{k}");
                if !all.contains(&key(&name)) && suffixed.insert(key(&name)) {
                    break name;
                }
                k += 1;
            };
            renamed.insert(i, name);
        }
        renamed
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn values(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn folder_names_are_unique_and_keep_the_plain_name_when_they_can() {
        let names = folder_names("nn.alpha", &values(&["3_00", "3#00", "25", "3 00"]));
        assert_eq!(
            names,
            [
                "nn.alpha=3_00",
                "nn.alpha=3_00-2",
                "nn.alpha=25",
                "nn.alpha=3_00-3"
            ]
        );
        // A suffixed name never takes another value's own name, nor differs only in case.
        let names = folder_names("p", &values(&["a b", "a_b", "a_b-2", "A_B"]));
        assert_eq!(names, ["p=a_b", "p=a_b-3", "p=a_b-2", "p=A_B-4"]);
        let long = "x".repeat(1000);
        let names = folder_names("p", &values(&[&long, &format!("{long}y")]));
        assert!(names.iter().all(|n| n.len() <= MAX_FOLDER_NAME + 3));
        assert_ne!(names[0], names[1]);
    }

    #[test]
    fn grid_points_are_the_product_first_key_outermost_and_seeds_parse() {
        let axes = [
            SweepAxis {
                param: "a".into(),
                values: values(&["1", "2"]),
            },
            SweepAxis {
                param: "b".into(),
                values: values(&["x", "y", "z"]),
            },
        ];
        let points = grid_points(&axes);
        assert_eq!(points.len(), 6);
        assert_eq!(
            points[1],
            [("a".into(), "1".into()), ("b".into(), "y".into())]
        );
        assert_eq!(
            points[3],
            [("a".into(), "2".into()), ("b".into(), "x".into())]
        );
        assert_eq!(
            point_folder_names(&points[..1]),
            ["a=1,b=x"],
            "parts joined by a comma"
        );
        assert_eq!(
            seed_values("1..5").unwrap(),
            values(&["1", "2", "3", "4", "5"])
        );
        assert_eq!(seed_values("3,1").unwrap(), values(&["3", "1"]));
        assert_eq!(
            seed_values("9223372036854775807").unwrap(),
            values(&["9223372036854775807"])
        );
        for bad in [
            "5..1",
            "a..b",
            "1..",
            "-1",
            "",
            "0..100000",
            "9223372036854775808",
            "1,18446744073709551615",
            "9223372036854775807..9223372036854775808",
        ] {
            assert!(seed_values(bad).is_err(), "{bad}");
        }
        let key_twice = |a: &str, b: &str| {
            check_axes(&[
                SweepAxis {
                    param: a.into(),
                    values: values(&["1"]),
                },
                SweepAxis {
                    param: b.into(),
                    values: values(&["2"]),
                },
            ])
        };
        assert!(key_twice("nn.alpha", "nn.alpha").is_err());
        assert!(key_twice("nn", "nn.alpha").is_err());
        key_twice("nn.alpha", "nn.alphabet").unwrap();
    }

    fn options(axes: &[(&str, &[&str])], random: Option<RandomSearch>) -> SweepOptions {
        SweepOptions {
            model: "m.xml".into(),
            config: None,
            sets: Vec::new(),
            axes: axes
                .iter()
                .map(|(param, v)| SweepAxis {
                    param: param.to_string(),
                    values: values(v),
                })
                .collect(),
            out_dir: "out".into(),
            force: false,
            plant: crate::experiment::PlantKind::Mujoco,
            plots: false,
            random,
            shard: None,
        }
    }

    /// Point i of the lazy points, and its folder name, are the i-th of the listed ones.
    fn assert_same_as_listed(opts: &SweepOptions) -> SweepPoints {
        let listed = sweep_points(opts).unwrap();
        let names = point_folder_names(&listed);
        let lazy = SweepPoints::new(opts).unwrap();
        assert_eq!(lazy.len(), listed.len());
        for (i, (point, name)) in listed.iter().zip(&names).enumerate() {
            assert_eq!(&lazy.point(i), point, "point {i}");
            assert_eq!(&lazy.folder_name(i), name, "folder of point {i}");
        }
        assert_eq!(lazy.iter().collect::<Vec<_>>(), listed);
        if let Some(first) = listed.first() {
            let keys: Vec<String> = first.iter().map(|(k, _)| k.clone()).collect();
            assert_eq!(lazy.keys(), keys);
        }
        lazy
    }

    #[test]
    fn points_by_index_are_the_listed_points_with_their_folder_names() {
        // A grid whose names cannot repeat: nothing is kept.
        let plain = options(
            &[
                ("a", &["1", "2", "3"]),
                ("b", &["x", "y"]),
                ("c", &["p", "q"]),
            ],
            None,
        );
        assert!(assert_same_as_listed(&plain).renamed.is_empty());
        // Names that repeat (TOML-distinct values, one sanitized name, or one name but for
        // case), a suffix that is another point's own name, and names cut at the limit.
        // Each part is under the limit, the joined name is not.
        let long = "x".repeat(196);
        let (long1, long2) = (format!("{long}1"), format!("{long}2"));
        for axes in [
            &[("a", &["3_00", "3#00", "3 00"][..]), ("b", &["1", "2"])][..],
            &[("a", &["a b", "a_b", "a_b-2", "A_B"]), ("b", &["u", "U"])],
            &[("k", &["v", "V", "v-2"])],
            &[("a", &[long1.as_str(), long2.as_str()]), ("b", &["1", "2"])],
        ] {
            let lazy = assert_same_as_listed(&options(axes, None));
            assert!(!lazy.renamed.is_empty(), "{axes:?}");
        }
        // Random search crossed with a grid; whole numbers in a small range repeat points.
        let random = |points, ranges: &[&str]| {
            Some(RandomSearch {
                points,
                seed: 3,
                ranges: ranges
                    .iter()
                    .map(|r| super::super::scale::parse_range(r, false).unwrap())
                    .collect(),
            })
        };
        let lazy = assert_same_as_listed(&options(
            &[("nn.seed", &["1", "2"])],
            random(40, &["nn.hidden=2:4", "nn.alpha=10.0:1000.0:log"]),
        ));
        assert!(
            lazy.renamed.is_empty(),
            "real draws do not repeat: {:?}",
            lazy.renamed
        );
        let lazy = assert_same_as_listed(&options(&[], random(30, &["nn.hidden=2:4"])));
        assert_eq!(lazy.renamed.len(), 27, "3 values, 30 points");
    }

    #[test]
    fn duplicates_are_the_same_toml_value() {
        for dup in [
            &["300", "300"][..],
            &["300", "3_00"],
            &["'pd'", "\"pd\""],
            &["1", " 1"],
        ] {
            let err = refuse_duplicates("k", &values(dup))
                .unwrap_err()
                .to_string();
            assert!(
                err.contains(dup[0].trim()) && err.contains("same value"),
                "{err}"
            );
        }
        refuse_duplicates("k", &values(&["300", "300.0", "3#00", "'300'"])).unwrap();
    }
}
