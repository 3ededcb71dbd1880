//! Layer `ros` (being written).
