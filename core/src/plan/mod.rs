//! Fixed-capacity trees, RRT, RRT-Connect and path shortcutting.
