//! File formats for rotorstate.
#![warn(missing_docs)]
