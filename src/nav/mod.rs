//! Layer `nav` (being written).
