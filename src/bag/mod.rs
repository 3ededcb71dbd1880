//! Layer `bag` (being written).
