//! Sensor placement (MODEL.md §4).
