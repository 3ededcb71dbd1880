//! Layer `train` (being written).
