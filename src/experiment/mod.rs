//! Experiments (`experiments/*.toml`) that reproduce the paper's tables into `results/`.
