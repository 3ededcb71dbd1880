//! Baseline value network `sarl` (being written).
