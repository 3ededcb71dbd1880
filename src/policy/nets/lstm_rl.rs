//! Baseline value network `lstm_rl` (being written).
