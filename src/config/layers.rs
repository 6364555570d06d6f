//! Where a configuration comes from: the built-in defaults, the model's preset, a user file and
//! `--set` overrides, merged as TOML tables (later wins), then deserialized with unknown keys
//! denied and range-checked.

use std::path::{Path, PathBuf};

use super::{clip, clip_message, Config, ConfigError, DEFAULT_TOML, TWO_LINK_TOML};

/// The preset that goes with a model file, if there is one: `configs/NAME.toml` when the model
/// is `.../models/NAME.xml` (the layout of this repository), else `NAME.toml` beside the model.
/// It holds what only makes sense for that arm: its PD gains and its reference.
pub fn preset_for(model: &Path) -> Option<PathBuf> {
    let stem = model.file_stem()?;
    let dir = model.parent()?;
    let mut name = stem.to_os_string();
    name.push(".toml");
    let mut candidates = Vec::new();
    if dir.file_name().is_some_and(|d| d == "models") {
        let parent = dir.parent().unwrap_or(Path::new(""));
        candidates.push(parent.join("configs").join(&name));
    }
    candidates.push(dir.join(&name));
    candidates.into_iter().find(|p| p.is_file())
}

/// The largest config file read (1 MiB): a config is a page of keys, and a device or a huge
/// file must not fill the memory.
pub const MAX_CONFIG_BYTES: u64 = 1 << 20;
/// The most dotted parts a `--set` key may have.
pub const MAX_SET_DEPTH: usize = 16;
/// The longest `--set` key (characters).
pub const MAX_SET_KEY_LEN: usize = 256;
/// The longest `--set` value (bytes, 64 KiB).
pub const MAX_SET_VALUE_LEN: usize = 64 << 10;

/// Reads a config file: a regular file (a FIFO would block and a device never end), of at most
/// [`MAX_CONFIG_BYTES`], UTF-8.
fn read_text(path: &Path) -> Result<String, ConfigError> {
    use std::io::Read;
    let read_err = |source| ConfigError::Read {
        path: path.to_path_buf(),
        source,
    };
    let meta = std::fs::metadata(path).map_err(read_err)?;
    if meta.is_dir() {
        return Err(read_err(std::io::Error::other("is a directory")));
    }
    if !meta.is_file() {
        return Err(ConfigError::NotAFile {
            path: path.to_path_buf(),
        });
    }
    let file = std::fs::File::open(path).map_err(read_err)?;
    let mut bytes = Vec::new();
    file.take(MAX_CONFIG_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(read_err)?;
    if bytes.len() as u64 > MAX_CONFIG_BYTES {
        return Err(ConfigError::TooLarge {
            path: path.to_path_buf(),
        });
    }
    String::from_utf8(bytes).map_err(|e| {
        read_err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("not UTF-8 text ({e})"),
        ))
    })
}

fn read_table(path: &Path) -> Result<toml::Table, ConfigError> {
    let text = read_text(path)?;
    let origin = path.display().to_string();
    let table = parse_table(&origin, &text)?;
    if table.is_empty() {
        return Err(ConfigError::Empty {
            path: path.to_path_buf(),
        });
    }
    Ok(table)
}

fn syntax_error(origin: &str, text: &str, e: &toml::de::Error) -> ConfigError {
    let at = e
        .span()
        .map(|span| {
            let before = &text[..span.start.min(text.len())];
            let line = before.matches('\n').count() + 1;
            let col = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
            format!(" at line {line}, column {col}")
        })
        .unwrap_or_default();
    ConfigError::Syntax {
        origin: origin.to_string(),
        at,
        message: clip_message(&e.message().trim().replace('\n', "; ")),
    }
}

fn parse_table(origin: &str, text: &str) -> Result<toml::Table, ConfigError> {
    text.parse::<toml::Table>()
        .map_err(|e| syntax_error(origin, text, &e))
}

fn merge(base: &mut toml::Table, over: toml::Table) {
    for (key, value) in over {
        match (base.get_mut(&key), value) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge(b, o),
            (_, value) => {
                base.insert(key, value);
            }
        }
    }
}

/// The value of `--set key=RAW`: a TOML value if `raw` parses as one (numbers, arrays,
/// booleans, quoted strings), else the raw text as a string (so `nn.activation=logistic` works
/// without quotes). Sweeps compare their values this way.
pub fn set_value(raw: &str) -> toml::Value {
    let raw = raw.trim();
    format!("v = {raw}")
        .parse::<toml::Table>()
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(raw.to_string()))
}

fn apply_set(table: &mut toml::Table, arg: &str) -> Result<(), ConfigError> {
    let set_err = |message: String| ConfigError::Set {
        arg: clip(arg),
        message,
    };
    let (key, raw) = arg
        .split_once('=')
        .ok_or_else(|| set_err("expected key=value, e.g. nn.alpha=300".into()))?;
    let key = key.trim();
    let raw = raw.trim();
    if key.split('.').count() > MAX_SET_DEPTH {
        return Err(set_err(format!(
            "the key has more than {MAX_SET_DEPTH} levels"
        )));
    }
    if key.chars().count() > MAX_SET_KEY_LEN {
        return Err(set_err(format!(
            "the key is longer than {MAX_SET_KEY_LEN} characters"
        )));
    }
    if raw.len() > MAX_SET_VALUE_LEN {
        return Err(set_err(format!(
            "the value is longer than 64 KiB ({MAX_SET_VALUE_LEN} bytes)"
        )));
    }
    let parts: Vec<&str> = key.split('.').collect();
    if key.is_empty() || parts.iter().any(|p| p.is_empty()) {
        return Err(set_err(
            "the key must be dotted words, e.g. nn.alpha".into(),
        ));
    }
    let value = set_value(raw);
    let (last, path) = parts.split_last().expect("split yields at least one part");
    let mut node = table;
    for (depth, part) in path.iter().enumerate() {
        let entry = node
            .entry(part.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        node = match entry {
            toml::Value::Table(t) => t,
            _ => {
                return Err(set_err(format!(
                    "`{}` is not a table",
                    parts[..=depth].join(".")
                )))
            }
        };
    }
    node.insert(last.to_string(), value);
    Ok(())
}

impl Config {
    /// The built-in defaults (`configs/default.toml`), which leave the PD gains and the
    /// reference to the arm's preset.
    pub fn default_preset() -> Self {
        Self::from_toml_str(DEFAULT_TOML, "built-in default preset")
            .expect("configs/default.toml is valid (checked by tests)")
    }

    /// The paper's experiment: the built-in defaults with the paper arm's preset
    /// (`configs/two_link.toml`), what `smfel run models/two_link.xml` uses.
    pub fn paper_arm() -> Self {
        let mut table = parse_table("built-in default preset", DEFAULT_TOML)
            .expect("configs/default.toml is valid TOML");
        let preset = parse_table("configs/two_link.toml", TWO_LINK_TOML)
            .expect("configs/two_link.toml is valid TOML");
        merge(&mut table, preset);
        Self::from_table(table, "configs/two_link.toml")
            .expect("configs/two_link.toml is valid (checked by tests)")
    }

    /// Parses a complete configuration from TOML text.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Self, ConfigError> {
        Self::from_table(parse_table(origin, text)?, origin)
    }

    /// Defaults, overlaid with the file at `path` (if any) and the `--set key=value` overrides;
    /// no model preset.
    pub fn load(path: Option<&Path>, sets: &[String]) -> Result<Self, ConfigError> {
        Self::load_layers(None, path, sets)
    }

    /// The configuration of a run on `model`: the defaults, the model's preset (see
    /// [`preset_for`]), the file at `path` (if any) and the `--set key=value` overrides.
    /// Returns it with the preset file used, if any.
    pub fn load_for_model(
        model: &Path,
        path: Option<&Path>,
        sets: &[String],
    ) -> Result<(Self, Option<PathBuf>), ConfigError> {
        let preset = preset_for(model);
        let mut config = Self::load_layers(preset.as_deref(), path, sets)?;
        if config.design.is_some() && config.trajectory.is_none() {
            // "auto" needs the reference: name it with whatever else a run would miss, at once.
            if let Ok(mj) = crate::mujoco::Model::from_xml(model) {
                config.check_runnable(&mj)?;
            }
        }
        config.resolve_design(model)?;
        Ok((config, preset))
    }

    /// Which layer gave each leaf key of the configuration of a run on `model` (layered as
    /// [`Config::load_for_model`] does): `"defaults"` (the built-in `configs/default.toml`),
    /// the preset's or the `--config` file's path, or `"--set"`. Keys no layer gives (serde's
    /// own defaults) are absent. A table given whole (an array of tables, `[[phases]]`) is one
    /// leaf.
    pub fn layer_origins(
        model: &Path,
        path: Option<&Path>,
        sets: &[String],
    ) -> Result<std::collections::BTreeMap<String, String>, ConfigError> {
        let mut origins = std::collections::BTreeMap::new();
        let mut note = |table: &toml::Table, layer: &str| {
            for key in leaf_keys(table) {
                origins.insert(key, layer.to_string());
            }
        };
        note(
            &parse_table("built-in default preset", DEFAULT_TOML)?,
            "defaults",
        );
        for p in preset_for(model).iter().map(PathBuf::as_path).chain(path) {
            note(&read_table(p)?, &p.display().to_string());
        }
        for arg in sets {
            let mut table = toml::Table::new();
            apply_set(&mut table, arg)?;
            note(&table, "--set");
        }
        Ok(origins)
    }

    fn load_layers(
        preset: Option<&Path>,
        path: Option<&Path>,
        sets: &[String],
    ) -> Result<Self, ConfigError> {
        let mut table = parse_table("built-in default preset", DEFAULT_TOML)?;
        // With [[phases]], the run lasts their sum unless a user's layer gives sim.duration_s.
        let default_duration = match table.get_mut("sim") {
            Some(toml::Value::Table(sim)) => sim.remove("duration_s"),
            _ => None,
        };
        let mut origin = String::from("config");
        for path in preset.into_iter().chain(path) {
            let layer = read_table(path)?;
            // A [trajectory] that names its kind replaces the one below whole (its keys differ),
            // but a `relative = true` one keeps the anchor keys it is read against.
            if let Some(t) = layer.get("trajectory").filter(|t| t.get("kind").is_some()) {
                let relative = t.get("relative").and_then(toml::Value::as_bool) == Some(true);
                match table.get_mut("trajectory") {
                    Some(toml::Value::Table(base)) if relative => {
                        base.retain(|k, _| crate::trajectory::ANCHOR_KEYS.iter().any(|a| **a == *k))
                    }
                    _ => {
                        table.remove("trajectory");
                    }
                }
            }
            merge(&mut table, layer);
            origin = path.display().to_string();
        }
        for arg in sets {
            apply_set(&mut table, arg)?;
        }
        if !sets.is_empty() {
            origin = format!("{origin} with --set");
        }
        super::phases::fill_duration(&mut table, default_duration);
        Self::from_table(table, &origin)
    }

    /// A config read back from its echo (the `config` of a `summary.json`, or the TOML of
    /// `smfel config`), through the loader: controller tables included, checked again.
    pub fn deserialize_echo<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let table = <toml::Table as serde::Deserialize>::deserialize(d)?;
        Self::from_table(table, "the echoed config").map_err(serde::de::Error::custom)
    }

    fn from_table(table: toml::Table, origin: &str) -> Result<Self, ConfigError> {
        let mut table = table;
        tables_are_tables(&table, origin)?;
        let specs = super::registry::tables();
        let taken = super::tables::take(&mut table, &specs, origin)?;
        let auto = super::design::take_auto(&mut table);
        let mut config: Config = serde_path_to_error::deserialize(toml::Value::Table(table))
            .map_err(|e| {
                let key = clip(&e.path().to_string());
                let mut message = e.inner().message().trim().replace('\n', "; ");
                if message.starts_with("unknown field") {
                    // The registered tables are not in the schema: name them too.
                    let parent = key.rsplit_once('.').map(|(p, _)| p);
                    let names: Vec<String> = specs
                        .iter()
                        .filter(|t| t.name.rsplit_once('.').map(|(p, _)| p) == parent)
                        .map(|t| format!("`{}`", t.name.rsplit('.').next().unwrap_or(t.name)))
                        .collect();
                    if !names.is_empty() {
                        let whose = if parent.is_some() {
                            "a registered scenario"
                        } else {
                            "a controller's table"
                        };
                        message = format!("{message}, or {whose}: {}", names.join(", "));
                    }
                }
                if message.starts_with("unknown field") {
                    if let Some(near) = super::keys::did_you_mean(&key) {
                        message = format!("{message}; did you mean `{near}`?");
                    }
                }
                let message = clip_message(&message);
                ConfigError::Key {
                    origin: origin.to_string(),
                    key,
                    message,
                }
            })?;
        config.controllers = taken.top;
        config.scenario.registered = taken.scenario;
        config.validate(origin)?;
        config.origin = origin.to_string();
        if !auto.is_empty() {
            config.design = Some(super::design::Design {
                auto,
                ..Default::default()
            });
        }
        Ok(config)
    }
}

/// The dotted leaf keys of `table` with their values: every value that is not a table (an
/// array of tables included), in the table's order.
pub fn leaves(table: &toml::Table) -> Vec<(String, &toml::Value)> {
    fn walk<'t>(prefix: &str, table: &'t toml::Table, out: &mut Vec<(String, &'t toml::Value)>) {
        for (k, v) in table {
            let key = if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            };
            match v {
                toml::Value::Table(t) => walk(&key, t, out),
                _ => out.push((key, v)),
            }
        }
    }
    let mut out = Vec::new();
    walk("", table, &mut out);
    out
}

/// The dotted leaf keys of `table` ([`leaves`]), sorted.
pub fn leaf_keys(table: &toml::Table) -> Vec<String> {
    let mut out: Vec<String> = leaves(table).into_iter().map(|(k, _)| k).collect();
    out.sort();
    out
}

/// The keys of the schema whose value is a table. serde would also read a struct from a list
/// of its fields in order (`scenario.payload = [1]`); a config must name its fields.
const TABLES: &[&str] = &[
    "sim",
    "pd",
    "nn",
    "nn.robust",
    "trajectory",
    "metrics",
    "log",
    "scenario",
    "scenario.payload",
    "scenario.friction",
    "scenario.disturbance",
    "scenario.sensor_noise",
    "scenario.actuator",
    "scenario.model_error",
];

fn tables_are_tables(table: &toml::Table, origin: &str) -> Result<(), ConfigError> {
    for key in TABLES {
        let mut at = Some(table);
        let mut value = None;
        for part in key.split('.') {
            value = at.and_then(|t| t.get(part));
            at = value.and_then(toml::Value::as_table);
        }
        if let Some(v) = value.filter(|v| !v.is_table()) {
            return Err(ConfigError::Key {
                origin: origin.to_string(),
                key: (*key).to_string(),
                message: not_a_table(v),
            });
        }
    }
    Ok(())
}

/// The message for a value that should be a table.
pub(crate) fn not_a_table(v: &toml::Value) -> String {
    format!(
        "expected a table ({{ key = value, ... }}), got {} {}",
        if v.is_array() || v.is_integer() {
            "an"
        } else {
            "a"
        },
        v.type_str()
    )
}

/// Whether `name` is a top-level table of the schema (`sim`, `nn`, `scenario`, …), which no
/// controller's table may take.
pub(crate) fn is_schema_table(name: &str) -> bool {
    TABLES.contains(&name)
}
