//! `rg-harness`: drives scenarios and writes reports.
use std::path::{Path, PathBuf};

use anyhow::Context as _;
use clap::{Parser, Subcommand};
use rg_harness::paper::{self, Method, Scenario};

#[derive(Parser)]
#[command(
    name = "rg-harness",
    version,
    about = "Scenarios, measurement and reports for the reduced-gradient controller"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum MethodArg {
    Ps,
    Pg,
    Rg,
    All,
}

#[derive(Subcommand)]
enum Command {
    /// Reproduce one of the paper's section-5 examples offline (no IPC).
    Paper {
        /// `fig2`, `fig4`, `fig6` (read from `<config-dir>/paper/`), or a path to a scenario file.
        #[arg(long)]
        scenario: String,
        /// Resolver; `all` runs the three into DIR/ps, DIR/pg, DIR/rg plus combined figures.
        #[arg(long, value_enum, default_value = "all")]
        method: MethodArg,
        /// Output directory.
        #[arg(long, default_value = "runs/paper")]
        out: PathBuf,
        /// Directory holding `paper/*.toml`.
        #[arg(long, default_value = "config")]
        config_dir: PathBuf,
    },
}

fn main() {
    let cli = Cli::parse();
    if let Err(e) = dispatch(cli) {
        eprintln!("rg-harness: {e:#}");
        let config_error = e.chain().any(|c| c.downcast_ref::<rg_harness::ConfigError>().is_some());
        std::process::exit(if config_error { 2 } else { 1 });
    }
}

fn dispatch(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Paper { scenario, method, out, config_dir } => paper_cmd(&scenario, method, &out, &config_dir),
    }
}

fn paper_cmd(scenario: &str, method: MethodArg, out: &Path, config_dir: &Path) -> anyhow::Result<()> {
    let path = Scenario::locate(scenario, config_dir);
    let sc = Scenario::load(&path)?;
    let methods: Vec<Method> = match method {
        MethodArg::Ps => vec![Method::Ps],
        MethodArg::Pg => vec![Method::Pg],
        MethodArg::Rg => vec![Method::Rg],
        MethodArg::All => Method::ALL.to_vec(),
    };
    let mut runs = Vec::new();
    for m in &methods {
        let run = paper::run(&sc, *m);
        let dir = if methods.len() == 1 { out.to_path_buf() } else { out.join(m.as_str()) };
        paper::write_run(&run, &sc, &dir)?;
        let s = &run.summary;
        println!(
            "{:<5} {:<3} samples {:>5}  max task error {:.2e}  limit violated {:<5}  basis changes {:>3}  H {:.4} -> {:.4}{}{}",
            s.scenario,
            s.method.as_str(),
            s.samples,
            s.max_task_error,
            s.joint_limit_violated,
            s.basis_changes,
            s.h_initial,
            s.h_final,
            s.iterations_to_99pct.map(|k| format!("  99% at {k}")).unwrap_or_default(),
            s.min_link_obstacle_distance
                .as_ref()
                .map(|d| format!("  min clearance per link {:?}", d.iter().map(|v| (v * 1e3).round() / 1e3).collect::<Vec<_>>()))
                .unwrap_or_default(),
        );
        runs.push(run);
    }
    if runs.len() > 1 {
        rg_harness::plot::figures(&runs, &sc, out).context("combined figures")?;
    }
    println!("wrote {}", out.display());
    Ok(())
}
