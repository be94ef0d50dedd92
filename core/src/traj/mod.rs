//! Time parameterisation of a joint path into a stream of setpoints.
