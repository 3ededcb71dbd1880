//! The fuzz targets, one file per kind of entry point.

pub mod bag;
pub mod cdr;
pub mod model;
pub mod params;

use super::runner::Target;

/// Every target, in report order.
pub fn all() -> Vec<&'static Target> {
    cdr::TARGETS
        .iter()
        .chain(params::TARGETS)
        .chain(bag::TARGETS)
        .chain(model::TARGETS)
        .collect()
}
