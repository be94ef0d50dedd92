//! Configuration spaces the planners search: the UR3's joint space and the
//! thesis's 2-D/3-D point spaces.
