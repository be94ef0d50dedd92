//! End-to-end scenarios across urplan's crates live in `tests/tests/`.
