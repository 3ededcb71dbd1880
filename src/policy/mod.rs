//! Layer `policy` (being written).
