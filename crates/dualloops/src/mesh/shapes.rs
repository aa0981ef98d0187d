//! Procedural closed surfaces with known answers, for tests and the demo.
