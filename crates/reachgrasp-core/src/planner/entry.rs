//! The seam a planner plugs into: its own settings ([`OwnSettings`]) and its registry entry
//! ([`PlannerEntry`]; [`Named`] for a planner with one name). The [`Registry`](super::Registry)
//! holds the entries.

use serde::de::DeserializeOwned;
use serde::Serialize;

use super::{GoalKind, Planner};

/// A `[planner]` setting that is out of range or of the wrong type: its key and what is
/// wrong. The harness reports it as bad input at `planner.<key>` of the experiment file.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("planner.{key}: {message}")]
pub struct SettingError {
    /// The `[planner]` key.
    pub key: String,
    /// What is wrong with its value.
    pub message: String,
}

impl SettingError {
    /// The error of `key`.
    pub fn new(key: impl Into<String>, message: impl Into<String>) -> Self {
        Self { key: key.into(), message: message.into() }
    }
}

/// A planner's own settings: the keys of the `[planner]` table it reads. Serde with
/// `Default`; the keys are the fields (found by serialising the default, so they are the
/// serde names); [`Self::validate`] checks the values.
pub trait OwnSettings: Serialize + DeserializeOwned + Default {
    /// The key and what is wrong, for a value out of range.
    fn validate(&self) -> Result<(), SettingError>;

    /// The keys this planner reads: the fields of its serialised default. A field the default
    /// does not serialise (an `Option` that defaults to `None`, one with
    /// `skip_serializing_if`) is missing from it: such settings must override `keys`.
    fn keys() -> Vec<String> {
        toml::Table::try_from(Self::default()).map(|t| t.keys().cloned().collect()).unwrap_or_default()
    }

    /// Reads this planner's keys out of the `[planner]` table's own keys (the other planners'
    /// are theirs) and checks them.
    fn from_table(own: &toml::Table) -> Result<Self, SettingError> {
        let keys = Self::keys();
        let mine: toml::Table = own.iter().filter(|(k, _)| keys.contains(k)).map(|(k, v)| (k.clone(), v.clone())).collect();
        let first = mine.keys().next().cloned().unwrap_or_default();
        let s: Self = toml::Value::Table(mine).try_into().map_err(|e: toml::de::Error| SettingError::new(first, e.message()))?;
        s.validate()?;
        Ok(s)
    }
}

/// No settings of its own.
impl OwnSettings for () {
    fn validate(&self) -> Result<(), SettingError> {
        Ok(())
    }
    fn keys() -> Vec<String> {
        Vec::new()
    }
    fn from_table(_: &toml::Table) -> Result<Self, SettingError> {
        Ok(())
    }
}

/// A registered planner name (or family of names).
pub trait PlannerEntry: Send + Sync {
    /// The names it answers to, as the "known: …" lists print them (`ikbirrt-<wgr name>`).
    fn names(&self) -> Vec<String>;
    /// The goals its planners plan to.
    fn goal_kind(&self) -> GoalKind;
    /// The `[planner]` keys its planners read.
    fn keys(&self) -> Vec<String>;
    /// The planner `name` stands for, its settings read from `own`; `None` when `name` is not
    /// this entry's, an error for a bad setting.
    fn build(&self, name: &str, own: &toml::Table) -> Option<Result<Box<dyn Planner>, SettingError>>;
    /// Checks the values of its keys in `own`.
    fn check(&self, own: &toml::Table) -> Result<(), SettingError>;
}

/// An entry for a planner with one name and settings `S`, made by `make`.
pub struct Named<S> {
    /// The name.
    pub name: &'static str,
    /// The goals it plans to.
    pub goal_kind: GoalKind,
    /// Builds the planner from its settings.
    pub make: fn(S) -> Box<dyn Planner>,
}

impl<S: OwnSettings + 'static> PlannerEntry for Named<S> {
    fn names(&self) -> Vec<String> {
        vec![self.name.to_string()]
    }
    fn goal_kind(&self) -> GoalKind {
        self.goal_kind
    }
    fn keys(&self) -> Vec<String> {
        S::keys()
    }
    fn build(&self, name: &str, own: &toml::Table) -> Option<Result<Box<dyn Planner>, SettingError>> {
        (name == self.name).then(|| S::from_table(own).map(self.make))
    }
    fn check(&self, own: &toml::Table) -> Result<(), SettingError> {
        S::from_table(own).map(drop)
    }
}
