//! Integration tests, built as one binary. Each module's purpose is on its line.
