//! What the command line prints: each result type of the library as JSON (`serde_json::Value`,
//! the shape `--json` promises) and as the text a person reads in a terminal. One module per
//! command; the CLI parses arguments, makes one library call and prints what these return, so
//! a Python binding or the live service can print the same words.
