//! Spillover transfer matrices and bias at the harmonics (MODEL.md §4).
