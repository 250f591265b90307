//! The names of the Welch estimate's choices, as a command line, a configuration or a script
//! gives them (docs/model.md §7.1): `hann | boxcar`, `constant | none`, `density | spectrum`,
//! `psd | csd | frf | coherence`, parsed by [`crate::config::choice`].

use std::str::FromStr;

use super::{Detrend, Quantity, Scaling, Window};
use crate::config::{choice, ConfigError};

impl Window {
    /// The window's name: `hann`, `boxcar` (the two [`FromStr`] reads), `force`, `exponential`.
    pub fn name(&self) -> &'static str {
        match self {
            Window::Hann => "hann",
            Window::Boxcar => "boxcar",
            Window::Force { .. } => "force",
            Window::Exponential { .. } => "exponential",
        }
    }
}

/// `hann` or `boxcar` (the impact-test windows take parameters and are not named).
impl FromStr for Window {
    type Err = ConfigError;
    fn from_str(text: &str) -> Result<Self, ConfigError> {
        choice(text, &[("hann", Window::Hann), ("boxcar", Window::Boxcar)])
    }
}

impl Detrend {
    /// The name [`FromStr`] reads: `constant` or `none`.
    pub fn name(&self) -> &'static str {
        match self {
            Detrend::Constant => "constant",
            Detrend::None => "none",
        }
    }
}

impl Scaling {
    /// The name [`FromStr`] reads: `density` or `spectrum`.
    pub fn name(&self) -> &'static str {
        match self {
            Scaling::Density => "density",
            Scaling::Spectrum => "spectrum",
        }
    }
}

/// `constant` (subtract the segment mean) or `none`.
impl FromStr for Detrend {
    type Err = ConfigError;
    fn from_str(text: &str) -> Result<Self, ConfigError> {
        choice(
            text,
            &[("constant", Detrend::Constant), ("none", Detrend::None)],
        )
    }
}

/// `density` (unit²/Hz) or `spectrum` (unit²).
impl FromStr for Scaling {
    type Err = ConfigError;
    fn from_str(text: &str) -> Result<Self, ConfigError> {
        let named = [
            ("density", Scaling::Density),
            ("spectrum", Scaling::Spectrum),
        ];
        choice(text, &named)
    }
}

/// `psd`, `csd`, `frf` or `coherence`.
impl FromStr for Quantity {
    type Err = ConfigError;
    fn from_str(text: &str) -> Result<Self, ConfigError> {
        let named = [
            ("psd", Quantity::Psd),
            ("csd", Quantity::Csd),
            ("frf", Quantity::Frf),
            ("coherence", Quantity::Coherence),
        ];
        choice(text, &named)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `text` parsed, or the error's message.
    fn parse<T: FromStr<Err = ConfigError>>(text: &str) -> Result<T, String> {
        text.parse::<T>().map_err(|e| e.to_string())
    }

    #[test]
    fn every_named_choice_is_read_by_its_name() {
        assert_eq!(parse("hann"), Ok(Window::Hann));
        assert_eq!(parse("boxcar"), Ok(Window::Boxcar));
        assert_eq!(parse("constant"), Ok(Detrend::Constant));
        assert_eq!(parse("none"), Ok(Detrend::None));
        assert_eq!(parse("density"), Ok(Scaling::Density));
        assert_eq!(parse("spectrum"), Ok(Scaling::Spectrum));
        assert_eq!(parse("psd"), Ok(Quantity::Psd));
        assert_eq!(parse("csd"), Ok(Quantity::Csd));
        assert_eq!(parse("frf"), Ok(Quantity::Frf));
        assert_eq!(parse("coherence"), Ok(Quantity::Coherence));
    }

    #[test]
    fn an_unknown_name_is_refused_with_the_names() {
        assert_eq!(
            parse::<Window>("hamming"),
            Err("expected hann or boxcar".into())
        );
        assert_eq!(
            parse::<Window>("force"),
            Err("expected hann or boxcar".into())
        );
        assert_eq!(
            parse::<Detrend>("linear"),
            Err("expected constant or none".into())
        );
        assert_eq!(
            parse::<Scaling>("loud"),
            Err("expected density or spectrum".into())
        );
        let q = parse::<Quantity>("Psd");
        assert_eq!(q, Err("expected psd, csd, frf or coherence".into()));
    }

    #[test]
    fn a_window_name_reads_back() {
        for w in [Window::Hann, Window::Boxcar] {
            assert_eq!(parse(w.name()), Ok(w));
        }
        assert_eq!(Window::Exponential { tau: 2.0 }.name(), "exponential");
        assert_eq!(Window::Force { width: 3 }.name(), "force");
        for d in [Detrend::Constant, Detrend::None] {
            assert_eq!(parse(d.name()), Ok(d));
        }
        for s in [Scaling::Density, Scaling::Spectrum] {
            assert_eq!(parse(s.name()), Ok(s));
        }
    }
}
