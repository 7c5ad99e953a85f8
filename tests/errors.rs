//! Bad inputs and the one-line answers they get (docs/ERRORS.md, one test per row).
