//! Synthetic clouds built in code (analytic surfaces seen from a camera), for the demo, tests and benches.
