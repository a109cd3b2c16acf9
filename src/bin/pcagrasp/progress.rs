//! The progress bar of `experiment` (reproduction configs) and `reproduce`.

/// A progress bar on stderr when it is a terminal (nothing otherwise): `tick` once per job.
pub struct Progress {
    total: usize,
    done: std::sync::atomic::AtomicUsize,
    terminal: bool,
}

impl Progress {
    pub fn new(total: usize) -> Self {
        use std::io::IsTerminal as _;
        Progress {
            total,
            done: Default::default(),
            terminal: std::io::stderr().is_terminal(),
        }
    }

    pub fn tick(&self, label: &str) {
        let done = self.done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        if self.terminal {
            let width = 40;
            let filled = width * done / self.total.max(1);
            eprint!(
                "\r[{}{}] {done}/{} {label:<8}",
                "#".repeat(filled),
                " ".repeat(width - filled),
                self.total
            );
            if done == self.total {
                eprintln!();
            }
        }
    }
}
