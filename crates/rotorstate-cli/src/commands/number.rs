//! Numbers in text output: [`rotorstate_report::render::num`].

pub use rotorstate_report::render::num;
