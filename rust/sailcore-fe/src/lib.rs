//! FE crate root (under construction).
