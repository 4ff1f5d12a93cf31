//! The statistics engine: formulas, design matrices, GLMs by IRLS, linear models with Type
//! III ANOVA and marginal means, two-sample tests and the seeded bootstrap — the analyses of
//! thesis §4.5 and Appendix I, validated against R (tests/fixtures/stats/).

pub mod bootstrap;
pub mod design;
pub mod firth;
pub mod fit;
pub mod formula;
pub mod frame;
pub mod glm;
pub mod glmm;
pub mod lm;
pub mod select;
pub mod shift;
pub mod tables;
pub mod thesis;
pub mod twosample;

pub use design::{Coding, Contrasts, Design};
pub use formula::Formula;
pub use frame::{Col, Frame};
pub use glm::{Family, GlmFit, Link};
