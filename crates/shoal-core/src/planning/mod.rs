//! Global guidance past walls, cul-de-sacs and mazes (docs/planning.md).
//!
//! The paper's law is local: its potentials have minima where an AUV stops short of the target. This
//! layer plans from the obstacle map as the engine sees it (every shape's signed distance, 2-D and
//! 3-D): the region is cut into cells classified for the required clearance ([`grid`]), a navigation
//! field T, the length of the shortest way from each cell to the target's safe area, is computed over
//! the free cells ([`field`]), and before each step every AUV's goal for the target terms is the point
//! at distance T along the field's descent ([`Plan::goal`]). The paper's law stays the local layer: it
//! keeps the formation and keeps off the obstacles, and pulls toward this goal instead of the target.
//!
//! Complete within its resolution: a way exists in the field whenever one exists that keeps c plus a
//! cell's diagonal, and every way it holds keeps c. Starts with no way are found before the run
//! ([`Plan::reach`]).

// Grid code reads several per-axis arrays (sizes, strides, offsets) with one axis index.
#![allow(clippy::needless_range_loop)]

mod assign;
pub mod field;
mod flyable;
pub mod grid;
pub mod guidance;
pub mod passage;
mod plan;
mod reachable;
mod report;
mod spec;

pub use assign::{assign, MAX_ASSIGNED};
pub use flyable::Flyability;
pub use guidance::{centre_start, Guidance, Setting};
pub use passage::{narrowest, passage_at, Passage};
pub use plan::{length, plans_made, region, NoWay, Plan};
pub use reachable::surely_reachable;
pub use report::PlanReport;
pub use spec::{
    Algorithm, GuidanceSpec, DEFAULT_PADDING, DEFAULT_PUSH_RATIO, DEFAULT_REPLAN,
    DEFAULT_RESOLUTION, MAX_CELLS,
};
