//! The planners experiment files can name, and each planner's own settings.
//!
//! A [`PlannerEntry`] answers to one name (`rrt-connect`) or a family (`ikbirrt`,
//! `ikbirrt-<wgr name>`) and builds the [`Planner`] with its settings read from the
//! `[planner]` table. [`Registry::builtin`] holds the thesis's four; a study resolves every
//! `factors.algorithm` name through a registry, so the "known: …" lists of its errors come
//! from it, and a planner of one's own is one [`Registry::register`] call (or one line in
//! `builtin`, for the harness's own).

pub use super::entry::{Named, OwnSettings, PlannerEntry, SettingError};
use super::{GoalKind, Planner};

/// Why a name did not resolve.
#[derive(Debug, Clone, PartialEq)]
pub enum ResolveError {
    /// No entry answers to the name.
    Unknown(String),
    /// The planner plans to the other kind of goal than the study offers.
    WrongGoal {
        /// The name.
        name: String,
        /// What the planner plans to.
        planner: GoalKind,
        /// What the study offers.
        study: GoalKind,
    },
    /// A setting of the planner is out of range: its `[planner]` key and what is wrong.
    Setting(SettingError),
}

/// The planners a study can name.
pub struct Registry {
    entries: Vec<Box<dyn PlannerEntry>>,
}

impl Registry {
    /// The thesis's planners: goal-biased RRT and RRT-Connect to a configuration, GR-RRT and
    /// IKBiRRT (all WGRs, or `ikbirrt-<wgr>`) to goal regions.
    pub fn builtin() -> Self {
        Self {
            entries: vec![
                super::rrt::entry(),
                super::rrt_connect::entry(),
                super::pose_goals::gr_rrt_entry(),
                super::pose_goals::gr_rrt_all_entry(),
                super::pose_goals::ikbirrt_entry(),
                super::anytime::rrt_star_entry(),
                super::anytime::gr_rrt_star_entry(),
            ],
        }
    }

    /// Adds `entry`; it answers before the entries already there (so it may shadow one).
    pub fn register(&mut self, entry: Box<dyn PlannerEntry>) {
        self.entries.insert(0, entry);
    }

    /// The names of the planners for `kind`, comma separated, for error messages.
    pub fn known(&self, kind: GoalKind) -> String {
        let mut names: Vec<String> = Vec::new();
        for n in self.entries.iter().filter(|e| e.goal_kind() == kind).flat_map(|e| e.names()) {
            if !names.contains(&n) {
                names.push(n);
            }
        }
        names.join(", ")
    }

    /// The planner `name` stands for in a study that offers `kind` goals.
    pub fn resolve(&self, name: &str, kind: GoalKind, own: &toml::Table) -> Result<Box<dyn Planner>, ResolveError> {
        for e in &self.entries {
            if let Some(built) = e.build(name, own) {
                let p = built.map_err(ResolveError::Setting)?;
                if p.goal_kind() != kind {
                    return Err(ResolveError::WrongGoal { name: name.into(), planner: p.goal_kind(), study: kind });
                }
                return Ok(p);
            }
        }
        Err(ResolveError::Unknown(name.into()))
    }

    /// The message of a [`ResolveError`], with the known names for `kind`.
    pub fn describe(&self, e: &ResolveError, kind: GoalKind) -> String {
        match e {
            ResolveError::Unknown(n) => format!("unknown algorithm `{n}` (known: {})", self.known(kind)),
            ResolveError::WrongGoal { name, planner, study } => {
                format!("`{name}` plans to {}; this study gives {} (its planners: {})", planner.describe(), study.describe(), self.known(kind))
            }
            ResolveError::Setting(e) => e.to_string(),
        }
    }

    /// Checks the `[planner]` table's own keys: each read by some registered planner, each
    /// value valid for every planner that reads it (also those the study does not name, so a
    /// bad value never waits for the study that uses it).
    pub fn check_settings(&self, own: &toml::Table) -> Result<(), SettingError> {
        self.check_keys(own)?;
        self.entries.iter().try_for_each(|e| e.check(own))
    }

    /// The first key of `own` that no registered planner reads, with the keys they do.
    pub fn check_keys(&self, own: &toml::Table) -> Result<(), SettingError> {
        let mut known: Vec<String> = self.entries.iter().flat_map(|e| e.keys()).collect();
        known.sort();
        known.dedup();
        match own.keys().find(|k| !known.contains(k)) {
            Some(k) => Err(SettingError::new(
                k.clone(),
                format!("unknown setting (shared: epsilon_deg, resolution_deg, max_iterations, time_limit_s; the planners': {})", known.join(", ")),
            )),
            None => Ok(()),
        }
    }
}

impl std::fmt::Debug for Registry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list().entries(self.entries.iter().flat_map(|e| e.names())).finish()
    }
}

impl Default for Registry {
    fn default() -> Self {
        Self::builtin()
    }
}
