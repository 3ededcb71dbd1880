//! Layer `policy`: joint state, action space, one-step lookahead, value networks, model files.

pub mod nets;
