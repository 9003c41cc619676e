//! A parameter study of any case (`sph-energy sweep --case FILE --vary KEY=V1,V2,…`): the case
//! run once per value of one or more of its keys (several keys vary together, value by value),
//! each run in its own directory named by the first key's value, with the resume of the paper's
//! matrix (a completed run of the same case is skipped). `study.toml` records the study in its
//! directory, so that `report` finds the runs and never mixes two studies.

use super::{RecordError, RunState, execute_in, record_once, state_of};
use crate::case::Case;
use crate::records::Summary;
use crate::run::{Observer, RunConfig, RunError};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// The file that records a study in its directory.
pub const STUDY_FILE: &str = "study.toml";

/// One varied key and its values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Vary {
    /// A dotted key of the case file: `tank.surge.period`, `fluid.nu`, `delta_sph.delta`.
    pub key: String,
    pub values: Vec<f64>,
}

/// A study: the base case (its TOML text) and the keys it varies.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Study {
    pub case: String,
    pub vary: Vec<Vary>,
}

/// One run of a study.
#[derive(Debug, Clone)]
pub struct StudyRun {
    pub index: usize,
    /// The value of each varied key, in the study's order.
    pub values: Vec<f64>,
    pub dir: PathBuf,
    pub case: Case,
}

/// Why a study cannot be set up.
#[derive(Debug, Error)]
pub enum StudyError {
    #[error("--vary {0:?}: {1}")]
    Vary(String, String),
    #[error("{key} = {value}: {source}")]
    Case {
        key: String,
        value: f64,
        source: Box<crate::case::CaseError>,
    },
    #[error(transparent)]
    Record(#[from] RecordError),
}

impl Vary {
    /// `KEY=V1,V2,…` as on the command line.
    pub fn parse(arg: &str) -> Result<Self, StudyError> {
        let bad = |why: &str| StudyError::Vary(arg.to_string(), why.to_string());
        let (key, values) = arg
            .split_once('=')
            .ok_or_else(|| bad("give KEY=V1,V2,… (a dotted key of the case, numbers)"))?;
        let key = key.trim();
        if key.is_empty() || key.split('.').any(|p| p.trim().is_empty()) {
            return Err(bad("the key is empty or has an empty part"));
        }
        let values = values
            .split(',')
            .map(|v| {
                v.trim()
                    .parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| bad(&format!("`{}` is not a finite number", v.trim())))
            })
            .collect::<Result<Vec<f64>, _>>()?;
        Ok(Vary {
            key: key.to_string(),
            values,
        })
    }
}

/// `text` with the dotted `key` set to `value` (tables on the way created where missing).
pub fn with_key(text: &str, key: &str, value: f64) -> Result<String, String> {
    let mut doc: toml::Table = toml::from_str(text).map_err(|e| e.to_string())?;
    let parts: Vec<&str> = key.split('.').collect();
    let mut table = &mut doc;
    for p in &parts[..parts.len() - 1] {
        table = table
            .entry(p.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            .as_table_mut()
            .ok_or_else(|| format!("`{p}` of `{key}` is not a table of the case"))?;
    }
    let leaf = parts[parts.len() - 1];
    if let Some(old) = table.get(leaf)
        && !matches!(old, toml::Value::Float(_) | toml::Value::Integer(_))
    {
        return Err(format!("`{key}` is not a number in the case ({old})"));
    }
    table.insert(leaf.to_string(), toml::Value::Float(value));
    Ok(toml::to_string(&doc).expect("a table serialises"))
}

/// The directory name of a run: the first key's last part and value (`period=3.7`).
pub fn run_name(key: &str, value: f64) -> String {
    format!("{}={value}", key.rsplit('.').next().unwrap_or(key))
}

impl Study {
    /// The runs of the study under `root`: every varied key has as many values, the first key's
    /// are distinct (they name the directories), and every case is valid.
    pub fn runs(&self, root: &Path) -> Result<Vec<StudyRun>, StudyError> {
        let Some(first) = self.vary.first() else {
            return Err(StudyError::Vary(String::new(), "nothing varied".into()));
        };
        let n = first.values.len();
        if n == 0 {
            return Err(StudyError::Vary(first.key.clone(), "no values".into()));
        }
        for v in &self.vary {
            if v.values.len() != n {
                return Err(StudyError::Vary(
                    v.key.clone(),
                    format!(
                        "{} values, where `{}` has {n}: keys varied together need as many",
                        v.values.len(),
                        first.key
                    ),
                ));
            }
        }
        if let Some((k, x)) = first
            .values
            .iter()
            .enumerate()
            .find(|(k, x)| first.values[..*k].contains(x))
        {
            return Err(StudyError::Vary(
                first.key.clone(),
                format!(
                    "value {k} ({x}) repeats an earlier one: every run needs its own directory"
                ),
            ));
        }
        (0..n)
            .map(|i| {
                let mut text = self.case.clone();
                for v in &self.vary {
                    text = with_key(&text, &v.key, v.values[i])
                        .map_err(|why| StudyError::Vary(v.key.clone(), why))?;
                }
                let case = Case::from_toml(&text).map_err(|source| StudyError::Case {
                    key: first.key.clone(),
                    value: first.values[i],
                    source: Box::new(source),
                })?;
                Ok(StudyRun {
                    index: i,
                    values: self.vary.iter().map(|v| v.values[i]).collect(),
                    dir: root.join(run_name(&first.key, first.values[i])),
                    case,
                })
            })
            .collect()
    }
}

/// State of a study run's directory.
pub fn state(run: &StudyRun) -> RunState {
    state_of(&run.dir, &run.case)
}

/// Run `run` unless it is completed (None when skipped); see [`execute_in`].
pub fn execute(
    run: &StudyRun,
    template: &RunConfig,
    obs: &mut dyn Observer,
) -> Result<Option<Summary>, RunError> {
    execute_in(&run.dir, &run.case, template, obs)
}

/// Write the study as `root/study.toml`, or check that it is the one recorded there; another
/// study is refused, under the root's lock.
pub fn write_study(study: &Study, root: &Path) -> Result<(), StudyError> {
    record_once(root, STUDY_FILE, study, "study", "study", |old| {
        let keys: Vec<String> = old
            .vary
            .iter()
            .map(|v| format!("{} = {:?}", v.key, v.values))
            .collect();
        keys.join(", ")
    })
    .map_err(StudyError::from)
}

/// The study recorded in `root`, if there is one.
pub fn read_study(root: &Path) -> Option<Result<Study, String>> {
    let text = std::fs::read_to_string(root.join(STUDY_FILE)).ok()?;
    Some(toml::from_str(&text).map_err(|e| e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_are_set_and_bad_ones_refused() {
        let text = "[fluid]\nnu = 0.01\n[tank.surge]\nperiod = 2\n";
        let t = with_key(text, "tank.surge.period", 3.5).unwrap();
        assert!(t.contains("period = 3.5"), "{t}");
        let t = with_key(text, "delta_sph.delta", 0.05).unwrap();
        assert!(
            t.contains("[delta_sph]") && t.contains("delta = 0.05"),
            "{t}"
        );
        assert!(with_key(text, "fluid.nu.x", 1.0).is_err());
        assert!(with_key("name = \"a\"\n", "name", 1.0).is_err());
        assert_eq!(
            Vary::parse("tank.surge.period=3, 3.5,4").unwrap().values,
            vec![3.0, 3.5, 4.0]
        );
        for bad in ["period", "=1,2", "a.=1", "a=1,x", "a=inf"] {
            assert!(Vary::parse(bad).is_err(), "{bad}");
        }
        assert_eq!(run_name("tank.surge.period", 3.7), "period=3.7");
    }
}
