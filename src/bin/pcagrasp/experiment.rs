//! `pcagrasp experiment`, `reproduce`, `merge`, `robustness` and `soak`: the commands that
//! run many trials and write `results/`.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context as _;

use crate::args::{ExperimentArgs, MergeArgs, ReproduceArgs, RobustnessArgs, SoakArgs};
use crate::progress::Progress;
use crate::shared::{exit_code, thread_pool};

pub fn cmd_experiment(args: ExperimentArgs) -> anyhow::Result<ExitCode> {
    use pcagrasp::experiment::{Experiment, ResultFiles, run_experiment_on};
    let text = std::fs::read_to_string(&args.config)
        .with_context(|| format!("reading {}", args.config.display()))?;
    if pcagrasp::experiment::paper::PaperConfig::is_paper_config(&text) {
        return cmd_paper_experiment(args);
    }
    anyhow::ensure!(
        args.shard.is_none(),
        "--shard: only for reproduction configs (experiments/table1.toml, ...)"
    );
    let mut exp = Experiment::load(&args.config)?;
    if let Some(rigs) = args.rigs {
        exp.rigs = arm_list("rigs", rigs)?;
    }
    if let Some(selections) = args.selections {
        exp.selections = arm_list("selections", selections)?;
    }
    let out = args
        .out
        .unwrap_or_else(|| PathBuf::from("results").join(&exp.name));
    eprintln!(
        "{}: {} objects × {} viewpoints",
        exp.name,
        exp.objects.len(),
        exp.viewpoints_per_object
    );
    let results = run_experiment_on(&exp, args.threads)?;
    let files = ResultFiles::new(&exp, &results)?;
    for path in files.write_into(&out)? {
        eprintln!("wrote {}", path.display());
    }
    print!("{}", files.summary_md());
    if let Some(dir) = &args.export_trials {
        let n = pcagrasp::experiment::export::export_trials(&exp, &results, dir)?;
        eprintln!("exported {n} trials to {}", dir.display());
    }
    eprintln!("{:.1} s", results.wall_s);
    Ok(ExitCode::SUCCESS)
}

/// The list of `--rigs` or `--selections` (`flag`), checked as the config's own lists are:
/// at least one entry, no repeats.
fn arm_list<T: PartialEq>(flag: &str, list: Vec<T>) -> anyhow::Result<Vec<T>> {
    anyhow::ensure!(!list.is_empty(), "--{flag}: the list is empty");
    if let Some(i) = (1..list.len()).find(|&i| list[..i].contains(&list[i])) {
        anyhow::bail!("--{flag}: entry {} repeats an earlier one", i + 1);
    }
    Ok(list)
}

fn cmd_paper_experiment(args: ExperimentArgs) -> anyhow::Result<ExitCode> {
    anyhow::ensure!(
        args.rigs.is_none() && args.selections.is_none(),
        "--rigs, --selections: only for experiment configs (experiments/physics_validation.toml, ...), not reproduction configs"
    );
    use pcagrasp::experiment::paper::{
        GitState, PaperConfig, PaperFiles, jobs, run_paper, write_shard,
    };
    let cfg = PaperConfig::load(&args.config)?;
    let num_jobs = jobs(&cfg, args.shard).len();
    eprintln!(
        "{} ({}): {} objects, {} jobs{}",
        cfg.name,
        cfg.reproduces,
        cfg.objects.len(),
        num_jobs,
        args.shard
            .map(|s| format!(" in shard {s}"))
            .unwrap_or_default()
    );
    let progress = Progress::new(num_jobs);
    let start = std::time::Instant::now();
    let run = thread_pool(args.threads)?
        .install(|| run_paper(&cfg, args.shard, &|| progress.tick(&cfg.name)))?;
    let git = GitState::of_config(&cfg);
    let paths = match args.shard {
        Some(shard) => {
            let out = args
                .out
                .context("--shard needs --out DIR (each shard writes its own folder)")?;
            write_shard(&out, &cfg, shard, &run, &git)?
        }
        None => {
            let out = args
                .out
                .unwrap_or_else(|| PathBuf::from("results").join(&cfg.name));
            let files = PaperFiles::new(&cfg, &run, &git)?;
            let paths = files.write_into(&out)?;
            if let Some(t) = files.get("table.md") {
                print!("{t}");
            }
            paths
        }
    };
    for path in paths {
        eprintln!("wrote {}", path.display());
    }
    eprintln!("{:.1} s", start.elapsed().as_secs_f64());
    Ok(ExitCode::SUCCESS)
}

pub fn cmd_reproduce(args: ReproduceArgs) -> anyhow::Result<ExitCode> {
    use pcagrasp::experiment::paper::{
        GitState, PaperConfig, PaperFiles, REPRODUCE_CONFIGS, jobs, reproduce_readme, run_paper,
    };
    let start = std::time::Instant::now();
    let configs: Vec<PaperConfig> = REPRODUCE_CONFIGS
        .iter()
        .map(|name| PaperConfig::load(&args.experiments.join(format!("{name}.toml"))))
        .collect::<Result<_, _>>()?;
    let total = configs.iter().map(|c| jobs(c, None).len()).sum();
    eprintln!("reproduce: {} configs, {total} jobs", configs.len());
    let progress = Progress::new(total);
    let pool = thread_pool(args.threads)?;
    let mut runs = Vec::with_capacity(configs.len());
    let mut revision = String::from("unknown");
    for cfg in configs {
        let run = pool.install(|| run_paper(&cfg, None, &|| progress.tick(&cfg.name)))?;
        let git = GitState::of_config(&cfg);
        revision = git.revision.clone();
        let files = PaperFiles::new(&cfg, &run, &git)?;
        files.write_into(&args.out.join(&cfg.name))?;
        runs.push((cfg, run, files));
    }
    let readme = reproduce_readme(&runs, &revision);
    let path = args.out.join("README.md");
    pcagrasp::files::write_atomic(&path, readme.as_bytes())
        .with_context(|| format!("writing {}", path.display()))?;
    for (cfg, _, _) in &runs {
        eprintln!("wrote {}", args.out.join(&cfg.name).display());
    }
    eprintln!(
        "wrote {}; {:.1} s",
        path.display(),
        start.elapsed().as_secs_f64()
    );
    Ok(ExitCode::SUCCESS)
}

pub fn cmd_merge(args: MergeArgs) -> anyhow::Result<ExitCode> {
    use pcagrasp::experiment::paper::{PaperFiles, merge_shards};
    let (cfg, run, git) = merge_shards(&args.shards)?;
    let files = PaperFiles::new(&cfg, &run, &git)?;
    for path in files.write_into(&args.out)? {
        eprintln!("wrote {}", path.display());
    }
    eprintln!(
        "merged {} shards of {}: {} rows",
        args.shards.len(),
        cfg.name,
        run.rows.len()
    );
    Ok(ExitCode::SUCCESS)
}

pub fn cmd_robustness(args: RobustnessArgs) -> anyhow::Result<ExitCode> {
    use pcagrasp::experiment::robustness::{Robustness, run_robustness, write_robustness};
    let r = Robustness::load(&args.config)?;
    let out = args
        .out
        .unwrap_or_else(|| PathBuf::from("results/robustness"));
    let t0 = std::time::Instant::now();
    let res = thread_pool(args.threads)?.install(|| run_robustness(&r))?;
    for path in write_robustness(&res, &out)? {
        eprintln!("wrote {}", path.display());
    }
    eprintln!(
        "{} sweep trials, {:.1} s",
        res.records.len(),
        t0.elapsed().as_secs_f64()
    );
    Ok(ExitCode::SUCCESS)
}

/// `MIN,MAX` as two numbers.
fn range(flag: &str, text: &str) -> anyhow::Result<(f64, f64)> {
    let parts: Vec<&str> = text.split(',').collect();
    let [a, b] = parts[..] else {
        anyhow::bail!("--{flag}: expected MIN,MAX, got {text:?}");
    };
    let num = |s: &str| {
        s.trim()
            .parse::<f64>()
            .with_context(|| format!("--{flag}: {s:?} is not a number"))
    };
    Ok((num(a)?, num(b)?))
}

pub fn cmd_soak(args: SoakArgs) -> anyhow::Result<ExitCode> {
    use pcagrasp::experiment::Experiment;
    use pcagrasp::experiment::soak::{
        SoakParams, TRIAL_BUDGET_MS, run_soak, soak_csv, summarize_soak,
    };
    let exp = Experiment::load(&args.config)?;
    let p = SoakParams {
        num_trials: args.trials,
        seed: args.seed,
        friction: range("friction", &args.friction)?,
        force_n: range("force", &args.force)?,
    };
    anyhow::ensure!(p.num_trials >= 1, "--trials must be at least 1");
    let t0 = std::time::Instant::now();
    let (_, records) = thread_pool(args.threads)?.install(|| run_soak(&exp, &p))?;
    let wall_s = t0.elapsed().as_secs_f64();
    if let Some(path) = &args.csv {
        pcagrasp::files::write_atomic(path, soak_csv(&records).as_bytes())
            .with_context(|| format!("writing {}", path.display()))?;
        eprintln!("wrote {}", path.display());
    }
    let s = summarize_soak(&records);
    println!(
        "soak: {} trials ({} s), {} successes, {} NaN, {} left the scene (farthest body {:.3} m)",
        s.trials,
        wall_s.round(),
        s.successes,
        s.non_finite,
        s.left_scene,
        s.max_body_distance_m
    );
    println!(
        "wall ms per trial: median {:.1}, p99 {:.1}, max {:.1}; over {TRIAL_BUDGET_MS} ms: {}",
        s.wall_ms[0], s.wall_ms[1], s.wall_ms[2], s.over_budget.0
    );
    if let (Some(c), Some(n)) = (s.cpu_ms, s.over_budget.1) {
        println!(
            "on-CPU ms per trial: median {:.1}, p99 {:.1}, max {:.1}; over {TRIAL_BUDGET_MS} ms: {n}",
            c[0], c[1], c[2]
        );
    }
    let cpu_over = s.over_budget.1.unwrap_or(s.over_budget.0);
    Ok(exit_code(
        s.non_finite == 0 && s.left_scene == 0 && cpu_over == 0,
    ))
}
