//! Baseline value network `cadrl` (being written).
