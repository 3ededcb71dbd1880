//! Layer `eval` (being written).
