//! What the command line prints: each result type of the library as JSON (`serde_json::Value`,
//! the shape `--json` promises) and as the text a person reads in a terminal. One module per
//! command; the CLI parses arguments, makes one library call and prints what these return, so
//! a Python binding or the live service can print the same words.

pub mod blade;
pub mod calibrate;
pub mod campbell;
pub mod daq;
pub mod design_filter;
pub mod estimate;
pub mod fit_shape;
pub mod format;
pub mod identify;
pub mod modal_test;
pub mod place;
pub mod resample;
pub mod sensors;
pub mod simulate;
pub mod spectrum;
pub mod spillover;
pub mod study;

pub use format::{finite, num};

/// An error and its causes (`source()` chain) on one line, joined by `: `; a cause whose text
/// the line already holds (an I/O error quoted by the message that wraps it) is not repeated,
/// and runs of white space (line breaks of a quoted parser message) become one space.
pub fn one_line(e: &(dyn std::error::Error + 'static)) -> String {
    let mut line = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        let text = c.to_string();
        if !line.contains(&text) {
            line.push_str(": ");
            line.push_str(&text);
        }
        cause = c.source();
    }
    line.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// The one line of a command-line parser's error message (`error: …`, continuation lines
/// joined), without its usage block, tips and the `error: ` prefix.
pub fn usage_line(rendered: &str) -> String {
    let message: Vec<&str> = rendered
        .lines()
        .take_while(|l| !l.starts_with("Usage:"))
        .map(str::trim)
        .filter(|l| {
            !l.is_empty() && !l.starts_with("tip:") && !l.starts_with("For more information")
        })
        .collect();
    message.join(" ").trim_start_matches("error: ").to_string()
}

#[cfg(test)]
mod tests {
    use super::one_line;

    /// An error wrapping another, which wraps a third already quoted by the first.
    #[test]
    fn an_error_chain_is_one_line_without_repeats() {
        #[derive(Debug)]
        struct E(&'static str, Option<Box<E>>);
        impl std::fmt::Display for E {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(self.0)
            }
        }
        impl std::error::Error for E {
            fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
                self.1.as_deref().map(|e| e as _)
            }
        }
        let e = E(
            "reading a.csv: no such file",
            Some(Box::new(E(
                "line\n 2",
                Some(Box::new(E("no such file", None))),
            ))),
        );
        assert_eq!(one_line(&e), "reading a.csv: no such file: line 2");
    }

    /// A message as clap renders it, typed by hand.
    #[test]
    fn a_usage_error_is_its_first_lines_without_usage_or_tips() {
        let text = "error: the following required arguments were not provided:\n  --out <OUT>\n\nUsage: rotorstate simulate --out <OUT>\n\nFor more information, try '--help'.\n";
        let want = "the following required arguments were not provided: --out <OUT>";
        assert_eq!(super::usage_line(text), want);
    }
}
