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
    /// The main job: start rg-controller and rg-plant, stream the configured scenario as
    /// setpoints over iceoryx2, measure, stop them, and report.
    ///
    /// Exit codes: 0 a clean run; 1 the run could not be made; 2 a bad config; and for a run
    /// that was not clean, the most serious of: 3 an unsafe reference (non-finite, over a
    /// velocity, acceleration or jerk bound, outside a joint limit, or a guard trip), 4 an
    /// allocation in a steady-state cycle, 5 a reference that never arrived, 6 no telemetry or
    /// no joint state, 7 rg-controller or rg-plant exited non-zero.
    Run {
        /// System configuration.
        #[arg(long, default_value = "config/default.toml")]
        config: PathBuf,
        /// Output directory (report.json, trajectory.csv).
        #[arg(long, default_value = "runs/latest")]
        out: PathBuf,
        /// Streaming time in seconds (overrides `harness.duration_s`).
        #[arg(long)]
        duration: Option<f64>,
        /// Instance name (overrides `instance`; services rg/<instance>/…).
        #[arg(long)]
        instance: Option<String>,
        /// Directory of rg-controller and rg-plant (default: next to rg-harness, or $RG_BIN_DIR).
        #[arg(long)]
        bin_dir: Option<PathBuf>,
        /// Start nothing: stream to the controller and plant (or servo driver) already running
        /// on the instance, and leave them running.
        #[arg(long)]
        attach: bool,
        /// The controller is on another host, reached through `rg-tunnel --side remote` on this
        /// one (implies --attach): ready when its first reference arrives; references lost on
        /// the way are reported, not a failure.
        #[arg(long)]
        remote: bool,
        /// Fault injection, `KIND@START[+LENGTH],…` in seconds of streaming; kinds nan, inf,
        /// huge, unreachable, wrong_version, wrong_dim, jump, pause, reset, replay,
        /// second_source, late_burst (crates/rg-cycle/README.md, "Testing the safety layer").
        #[arg(long)]
        inject: Option<String>,
        /// Setpoints per second (default `harness.setpoint_rate_hz`, at most the controller's
        /// rate); the motion streamed is the same at every rate.
        #[arg(long)]
        setpoint_rate: Option<f64>,
        /// Send the path's velocity with each setpoint (`FLAG_FEED_FORWARD`).
        #[arg(long)]
        feed_forward: bool,
        /// Send each setpoint up to this many µs after its stamp (uniform random).
        #[arg(long, default_value_t = 0.0)]
        stream_jitter_us: f64,
    },
    /// Latency and jitter suite: fixed-rate at 1 kHz and 10 kHz with an OS-floor probe alongside,
    /// triggered with a raw iceoryx2 ping-pong floor interleaved; one report (benches/README.md).
    Bench {
        /// System configuration of the fixed-rate job.
        #[arg(long, default_value = "config/default.toml")]
        config: PathBuf,
        /// Output directory.
        #[arg(long, default_value = "runs/bench")]
        out: PathBuf,
        /// Seconds per phase.
        #[arg(long, default_value_t = 10.0)]
        duration: f64,
        /// Fixed-rate phase rate(s) in Hz, comma-separated (default 1000,10000).
        #[arg(long, value_delimiter = ',')]
        rate: Vec<f64>,
        /// Instance prefix (services rg/<prefix>_<phase>/…).
        #[arg(long, default_value = "bench")]
        instance: String,
        /// Directory of rg-controller and rg-plant.
        #[arg(long)]
        bin_dir: Option<PathBuf>,
        /// A further job (system config) whose fixed-rate compute time is measured beside the
        /// main one's at the same rates (repeatable), e.g. `--config config/panda.toml
        /// --compare config/default.toml`.
        #[arg(long)]
        compare: Vec<PathBuf>,
    },
    /// Tracking against setpoint rate, interpolation delay and feed-forward, measured in one run
    /// (crates/rg-cycle/README.md, "Setpoint streams"): a table, a plot, a JSON.
    Streams {
        /// The job.
        #[arg(long, default_value = "config/panda.toml")]
        config: PathBuf,
        /// Output directory.
        #[arg(long, default_value = "runs/streams")]
        out: PathBuf,
        /// Seconds per run.
        #[arg(long, default_value_t = 4.0)]
        duration: f64,
        /// Setpoint rates, Hz.
        #[arg(long, value_delimiter = ',', default_value = "1000,250,100,30")]
        rate: Vec<f64>,
        /// Interpolation delays, ms.
        #[arg(long, value_delimiter = ',', default_value = "0,40")]
        delay: Vec<f64>,
        /// Instance prefix.
        #[arg(long, default_value = "streams")]
        instance: String,
        /// Directory of rg-controller and rg-plant.
        #[arg(long)]
        bin_dir: Option<PathBuf>,
    },
    /// A live terminal view of a running controller, read-only: status, codes, rate, overruns,
    /// latency percentiles, joints against their limits, task error (crates/rg-harness/README.md, "monitor").
    Monitor {
        /// The job's system config (instance, limits, task).
        #[arg(long, default_value = "config/default.toml")]
        config: PathBuf,
        /// Override the config's instance.
        #[arg(long)]
        instance: Option<String>,
        /// Redraw period, ms.
        #[arg(long, default_value_t = 500)]
        interval_ms: u64,
        /// Stop after this many seconds (default: until Ctrl-C).
        #[arg(long)]
        duration: Option<f64>,
        /// Print frames one after another instead of redrawing the screen.
        #[arg(long)]
        plain: bool,
    },
    /// The IPC floor's echo process (started by `bench`): answers each setpoint at once.
    Echo {
        /// Instance to serve.
        #[arg(long)]
        instance: String,
        /// Pin to this core.
        #[arg(long)]
        cpu: Option<usize>,
    },
    /// Print a model's forward kinematics and geometric Jacobian at `q` as JSON, for checking
    /// a model: `{"position":[x,y,z],"rotation":[[..],[..],[..]],"jacobian":[[6 rows of N]],
    /// "units":["rad" or "m" per joint]}`.
    Kinematics {
        /// `panda`, `iiwa`, `ur5e`, or a URDF file (`PATH.urdf`; its serial chain, see
        /// `rg_core::urdf`).
        #[arg(long)]
        robot: String,
        /// A URDF's first link: the chain starts there, and its frame is the base frame
        /// (default: the root link).
        #[arg(long)]
        base: Option<String>,
        /// A URDF's end link: the chain from the base to it (a tree, e.g. a gripper's fingers,
        /// needs one; default: the end of the one moving branch).
        #[arg(long)]
        tip: Option<String>,
        /// Joint positions, comma-separated: rad, m for a prismatic joint (7 for the Panda and
        /// the iiwa, 6 for the UR5e, the URDF chain's joint count for a file, 1 to 8).
        #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
        q: Vec<f64>,
    },
    /// Reproduce one of the paper's section-5 examples offline (no IPC).
    Paper {
        /// `fig2`, `fig4`, `fig6` (read from `<config-dir>/paper/`), a spatial scenario's name
        /// (`<config-dir>/robots/<name>.toml`, e.g. `panda_circle`), or a path to a scenario file.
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
    /// Draw a run of `rg-harness run` with MuJoCo, offscreen (EGL; no GPU or display): the
    /// robot as its joint states put it, the hand's reference path and its measured path, into
    /// `<run>/render/frame_NNNN.png` and `<run>/render.gif` (crates/rg-harness/README.md).
    Render {
        /// The run's output directory (its `states.csv` and `trajectory.csv`).
        #[arg(long, default_value = "runs/latest")]
        run: PathBuf,
        /// The run's system config: its `plant.urdf` is the robot drawn.
        #[arg(long, default_value = "config/panda_mujoco.toml")]
        config: PathBuf,
        /// The robot's URDF, in place of the config's `plant.urdf` (e.g. a servo-model run:
        /// config/robots/panda_inertial.urdf).
        #[arg(long)]
        urdf: Option<PathBuf>,
        /// Frames per second of the run's time.
        #[arg(long, default_value_t = 20.0)]
        fps: f64,
    },
    /// Re-run the controller's cycle on a black-box recording (`rg-controller` writes them on a
    /// fault, on SIGUSR1 and when it stops): every recorded reference must come out bit for
    /// bit; plot the window (joints and limits, task error, status bits).
    ///
    /// Exit codes: 0 every reference reproduced; 1 the replay could not be made (an unreadable,
    /// truncated or corrupt recording; its configuration changed since, without --config); 2 a
    /// bad config; 3 references differ from the recording.
    Replay {
        /// The recording (`.rgbb`).
        file: PathBuf,
        /// The configuration to build the controller from (default: the one recorded).
        #[arg(long)]
        config: Option<PathBuf>,
        /// Output directory (replay.png, replay.json).
        #[arg(long, default_value = "runs/replay")]
        out: PathBuf,
    },
}

fn main() {
    let cli = Cli::parse();
    if let Err(e) = dispatch(cli) {
        eprintln!("rg-harness: {e:#}");
        let code = if let Some(verdict) = e.downcast_ref::<rg_harness::live::NotClean>() {
            verdict.exit_code()
        } else if e.downcast_ref::<rg_harness::replay::Mismatch>().is_some() {
            rg_harness::replay::Mismatch::EXIT_CODE
        } else {
            rg_harness::ConfigError::exit_code(&e)
        };
        std::process::exit(code);
    }
}

fn dispatch(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Kinematics { robot, base, tip, q } => kinematics_cmd(&robot, base.as_deref(), tip.as_deref(), &q),
        Command::Render { run, config, urdf, fps } => {
            let r = rg_harness::render::run(&rg_harness::render::RenderOptions { run, config, urdf, fps })?;
            println!("rendered {} frames: {} (the first: {})", r.frames, r.gif.display(), r.first.display());
            Ok(())
        }
        Command::Replay { file, config, out } => replay_cmd(rg_harness::replay::ReplayOptions { file, config, out }),
        Command::Echo { instance, cpu } => rg_harness::bench::floor::echo(&instance, cpu),
        Command::Monitor { config, instance, interval_ms, duration, plain } => {
            rg_harness::monitor::run(&rg_harness::monitor::MonitorOptions {
                config,
                instance,
                interval: std::time::Duration::from_millis(interval_ms.max(10)),
                duration: duration.map(std::time::Duration::from_secs_f64),
                plain,
            })
        }
        Command::Streams { config, out, duration, rate, delay, instance, bin_dir } => {
            let opts = rg_harness::streams::StreamsOptions {
                config,
                out: out.clone(),
                duration_s: duration,
                rates_hz: rate,
                delays_ms: delay,
                instance,
                bin_dir,
            };
            let rows = rg_harness::streams::run(&opts)?;
            println!("{}", rg_harness::streams::table(&rows));
            println!("wrote {}", out.display());
            if rows.iter().any(|r| r.violations > 0) {
                anyhow::bail!("a reference exceeded its velocity, acceleration or jerk bound");
            }
            Ok(())
        }
        Command::Bench { config, out, duration, rate, instance, bin_dir, compare } => {
            let rates_hz = if rate.is_empty() { vec![1000.0, 10_000.0] } else { rate };
            let opts = rg_harness::bench::BenchOptions {
                config,
                out: out.clone(),
                duration_s: duration,
                rates_hz,
                instance,
                bin_dir,
                compare,
            };
            let report = rg_harness::bench::run(&opts)?;
            println!("{}", rg_harness::bench::table(&report));
            println!("wrote {}", out.display());
            Ok(())
        }
        Command::Paper { scenario, method, out, config_dir } => paper_cmd(&scenario, method, &out, &config_dir),
        Command::Run {
            config,
            out,
            duration,
            instance,
            bin_dir,
            attach,
            remote,
            inject,
            setpoint_rate,
            feed_forward,
            stream_jitter_us,
        } => {
            let opts = rg_harness::live::LiveOptions {
                config,
                out: out.clone(),
                duration_s: duration,
                instance,
                bin_dir,
                attach,
                remote,
                inject,
                stream: rg_harness::live::StreamOptions {
                    setpoint_rate_hz: setpoint_rate,
                    feed_forward,
                    jitter_us: stream_jitter_us,
                },
            };
            let report = rg_harness::live::run(&opts)?;
            println!("{}", rg_harness::live::table(&report));
            println!("wrote {}", out.display());
            if remote && report.references_missing > 0 {
                let sent = report.references_received + report.references_missing;
                println!(
                    "through the tunnel: {} of {sent} references lost ({:.2} %)",
                    report.references_missing,
                    100.0 * report.references_missing as f64 / sent.max(1) as f64
                );
            }
            let problems = report.problems(remote);
            if !problems.is_empty() {
                return Err(rg_harness::live::NotClean(problems).into());
            }
            Ok(())
        }
    }
}

fn kinematics_cmd(robot: &str, base: Option<&str>, tip: Option<&str>, q: &[f64]) -> anyhow::Result<()> {
    if q.iter().any(|v| !v.is_finite()) {
        anyhow::bail!("--q needs finite joint positions (rad, m), got {q:?}");
    }
    if robot.ends_with(".urdf") {
        let text = std::fs::read_to_string(robot).with_context(|| format!("reading {robot}"))?;
        let chain = rg_core::urdf::serial_chain_between(&text, base, tip).with_context(|| robot.to_string())?;
        // The chain length is a compile-time constant: one instance per supported length.
        macro_rules! by_len {
            ($($n:literal)*) => {
                match q.len() {
                    $($n => {
                        let chain = chain.chain::<$n>()
                            .with_context(|| format!("{robot} as a {}-joint chain", $n))?;
                        print_kinematics(robot, &chain, q)
                    })*
                    n => anyhow::bail!("--q has {n} angles; URDF chains of 1 to 8 joints are supported"),
                }
            };
        }
        return by_len!(1 2 3 4 5 6 7 8);
    }
    for (flag, given) in [("--base", base.is_some()), ("--tip", tip.is_some())] {
        if given {
            anyhow::bail!("{flag} is for a URDF robot; {robot:?} is built in");
        }
    }
    match robot {
        "panda" => print_kinematics(robot, &rg_core::chain::panda(), q),
        "iiwa" | "iiwa14" => print_kinematics(robot, &rg_core::chain::iiwa14(), q),
        "ur5e" => print_kinematics(robot, &rg_core::chain::ur5e(), q),
        other => anyhow::bail!("--robot {other:?}: known robots are panda, iiwa and ur5e, or give a PATH.urdf"),
    }
}

/// `robot`'s pose and Jacobian at `q` as JSON (`q` must have its `N` angles).
fn print_kinematics<const N: usize>(robot: &str, chain: &rg_core::chain::Chain<N>, q: &[f64]) -> anyhow::Result<()> {
    if q.len() != N {
        anyhow::bail!("--q needs {N} joint positions (rad, m) for {robot}, got {}", q.len());
    }
    let k = chain.kinematics(&rg_core::Vector::<N>::from_column_slice(q));
    let rows = |r: usize, c: usize, f: &dyn Fn(usize, usize) -> f64| -> Vec<Vec<f64>> {
        (0..r).map(|i| (0..c).map(|j| f(i, j)).collect()).collect()
    };
    let json = serde_json::json!({
        "position": [k.pose.p[0], k.pose.p[1], k.pose.p[2]],
        "rotation": rows(3, 3, &|i, j| k.pose.r[(i, j)]),
        "jacobian": rows(6, N, &|i, j| k.jacobian[(i, j)]),
        "units": chain.kinds().iter().map(|kind| kind.unit()).collect::<Vec<_>>(),
    });
    println!("{json}");
    Ok(())
}

fn replay_cmd(opts: rg_harness::replay::ReplayOptions) -> anyhow::Result<()> {
    let s = rg_harness::replay::run(&opts)?;
    println!(
        "replayed {} cycles (seq {}–{}, {:.3} s, {} setpoints) of a recording made on {} (fault: {}) with {}",
        s.cycles, s.seq.0, s.seq.1, s.span_s, s.setpoints, s.reason, s.fault, s.config
    );
    println!("wrote {}", opts.out.display());
    if let Some(&first) = s.mismatched_seqs.first() {
        return Err(rg_harness::replay::Mismatch { differ: s.mismatched_seqs.len(), cycles: s.cycles, first }.into());
    }
    println!("every reference reproduced bit for bit");
    Ok(())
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
        let run = paper::run(&sc, *m)?;
        let dir = if methods.len() == 1 { out.to_path_buf() } else { out.join(m.as_str()) };
        paper::write_run(&run, &sc, &dir)?;
        let s = &run.summary;
        println!(
            "{:<5} {:<3} samples {:>5}  max task error {:.2e}{}  limit violated {:<5} (margin {:.3} {})  basis changes {:>3}  H {:.4} -> {:.4}{}{}",
            s.scenario,
            s.method.as_str(),
            s.samples,
            s.max_task_error,
            if sc.task_dim() == 6 { format!(" / {:.2e} rad", s.max_orientation_error) } else { String::new() },
            s.joint_limit_violated,
            s.min_limit_margin,
            rg_core::chain::common_unit(&sc.joint_kinds()),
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
