//! A hardware trial's row: the reach columns plus how the execution went ([`HardwareColumns`]),
//! and the `approach` factor's levels ([`Approach`]).

use crate::runner::reach::ReachColumns;
use crate::store::Row;

crate::row_schema! {
    /// The hardware stage's columns, after the reach columns: the trial's execution settings
    /// and how executing its smoothed path through the simulated controller went. Columns
    /// undefined for a path that was not executed are null.
    pub struct HardwareColumns {
        /// `none`: planned to the grasp itself; `final`: planned to the grasp backed off by
        /// twice the finger length, then a straight approach; `object-aware`: as `final`,
        /// with the target object in the planner's model and each goal's approach checked by
        /// the planner itself.
        pub approach: String,
        /// The planner's clearance d_min (scene units).
        pub d_min: f64,
        /// Goal configurations the planner refused because their straight approach was
        /// blocked (`object-aware` only; 0 otherwise).
        pub approaches_refused: u64,
        /// How execution went: `completed`, `alarm`, `rejected`, `no_path`,
        /// `approach_blocked` (no collision-free straight approach) or `client_error`.
        pub execution: String,
        /// Whether the whole trajectory was accepted and the arm came to rest.
        pub executed: bool,
        /// The alarm number, when an alarm stopped the arm.
        pub alarm_code: Option<i64>,
        /// What touched what (`finger-left touched mug`).
        pub alarm: Option<String>,
        /// The alarm's class: `finger-object`, `arm-object`, `wire-obstacle`,
        /// `gripper-obstacle`, `arm-obstacle`, `wire-object` or `limit`.
        pub contact: Option<String>,
        /// A refused request: its result and subcode.
        pub reject_result: Option<i64>,
        /// The subcode of the refusal.
        pub reject_subcode: Option<i64>,
        /// Trajectory points streamed (point 0 included).
        pub trajectory_points: Option<u64>,
        /// BUSY replies, each answered by a resend.
        pub busy_replies: Option<u64>,
        /// The trajectory's planned duration, seconds.
        pub planned_duration_s: Option<f64>,
        /// Simulated time from the first increment until the arm rested or stopped, seconds.
        pub execution_time_s: Option<f64>,
        /// Largest |commanded − fed back| over joints during the motion, degrees.
        pub tracking_error_max_deg: Option<f64>,
        /// Largest |final fed-back − planned final| over joints, degrees.
        pub final_error_deg: Option<f64>,
        /// Grade of the grasp at the executed final pose.
        pub executed_grade: Option<f64>,
        /// Grasp success at the executed final pose (a completed execution graded ≥ 0.7).
        pub executed_grasp_success: bool,
    }
}

/// A row of the hardware stage.
pub type HardwareRow = Row<(ReachColumns, HardwareColumns)>;

/// How a hardware trial reaches its grasp (the `approach` factor).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Approach {
    /// `none`: the planner's goal is the grasp itself; the gripper is in its model against
    /// the obstacles, the target object is not.
    None,
    /// `final` (thesis ch. 5): the goal is the grasp backed off by twice the finger length,
    /// then a straight approach checked against the obstacles after planning. A blocked
    /// approach ends the trial (`approach_blocked`): the grasp needs a second planning step.
    Final,
    /// `object-aware` (beyond the thesis): as `final`, with the target object in the
    /// planner's model ([`WithSolid`]: the links and the open gripper keep d_min from it, the
    /// space between the pads excepted) and each goal's straight approach checked by the
    /// planner before the goal becomes a root ([`ApproachCheck`]), against the obstacles and
    /// the object; a goal whose approach is blocked is refused and another is drawn.
    ObjectAware,
}

impl Approach {
    /// Every level, in the order the help lists them.
    pub const ALL: [Approach; 3] = [Approach::None, Approach::Final, Approach::ObjectAware];

    /// The level's name in experiment files and rows.
    pub fn name(self) -> &'static str {
        match self {
            Approach::None => "none",
            Approach::Final => "final",
            Approach::ObjectAware => "object-aware",
        }
    }

    /// The level named `name`.
    pub fn parse(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|a| a.name() == name)
    }

    /// Whether the planner's goal is backed off and reached by a straight approach.
    pub fn backs_off(self) -> bool {
        self != Approach::None
    }
}
