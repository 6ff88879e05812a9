//! `rg-harness bench`: latency and jitter against the floors the OS and the transport impose
//! in the same run (benches/README.md).
//!
//! Phases, each `duration` seconds, one after the other on the same machine:
//! 1. **fixed-rate** at 1 kHz and 10 kHz (or `--rate`): the configured job with the controller
//!    clocked, an [OS-floor probe](probe) at the same rate and with the same pinning and priority
//!    running alongside;
//! 2. **triggered**: controller in `triggered` mode (one cycle per arriving setpoint), setpoints
//!    at `harness.setpoint_rate_hz`, so end-to-end is processing + IPC only; and in the same
//!    seconds the **IPC floor**, [`floor`]'s raw ping-pong over the same services and payloads
//!    at about the same rate, interleaved with the setpoints (each round trip kept only where
//!    the other stream stayed clear of it, [`hops::apart`]), so that the two are measured at the
//!    same moments with the same neighbours running;
//! 3. **compare** (`--compare CONFIG`, repeatable): each further job clocked at the same rates,
//!    for its compute time beside the main job's (e.g. the Panda's pose cycle beside the
//!    planar arm's), in `compute_by_job`.
//!
//! **In situ** (`in_situ`): the job's step and whole cycle in a hot loop in this process
//! ([`hot`]), timed before the first fixed-rate phase and again after a second run of it whose
//! controller spins to each deadline instead of sleeping (`spin_us` one µs short of the period,
//! `fifo_priority = 0`): the live compute time and the cycle's phases
//! (`rg_ipc::messages::phase`, from the telemetry) beside the hot figures, sleeping and
//! spinning. Spinning keeps the caches of the controller's core warm, so the two runs separate
//! cold caches from the work itself. A third run adds the opt-in warm-up
//! (`controller.warm_up`: the cycle pre-run on a copy when the spin starts). The ratios
//! `compute_p50_over_hot_step` and `compute_p99_over_hot_step` judge the live cycle (sleeping,
//! as deployed by default) against the hot step of the same run, `compute_p50_over_hot_cycle`
//! and `compute_p99_over_hot_cycle` against the same whole cycle hot (its own work: what the
//! live loop adds).
//!
//! Every quantity goes to a `.hgrm` file; `report.json`, `percentiles.png`,
//! `wakeup_timeseries.png` and `wakeup_intervals.csv` (per-second p50/p99/max) summarise.
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use anyhow::{bail, Context as _};
use rg_ipc::messages::status;
use rg_rt::stats::{LatencyHistogram, Percentiles};
use serde::Serialize;

use crate::live::{self, Granted};

pub mod floor;
pub mod hops;
pub mod hot;
pub mod machine;
mod plot;
pub mod probe;

/// What `rg-harness bench` was asked to do.
#[derive(Debug, Clone)]
pub struct BenchOptions {
    /// System configuration (the job of the fixed-rate phases).
    pub config: PathBuf,
    /// Output directory.
    pub out: PathBuf,
    /// Seconds per phase.
    pub duration_s: f64,
    /// Fixed-rate phases' rates (default 1 kHz and 10 kHz).
    pub rates_hz: Vec<f64>,
    /// Instance prefix.
    pub instance: String,
    /// Where the binaries are.
    pub bin_dir: Option<PathBuf>,
    /// Further jobs whose fixed-rate compute time is measured beside the main one's.
    pub compare: Vec<PathBuf>,
}

/// One job's compute time (wake → reference published) at one fixed rate.
#[derive(Debug, Clone, Serialize)]
pub struct ComputeRow {
    /// The job's scenario.
    pub scenario: String,
    /// Joints and task coordinates.
    pub shape: String,
    /// Controller rate.
    pub rate_hz: f64,
    /// Cycles run.
    pub cycles: u64,
    /// Compute percentiles.
    pub compute: Percentiles,
}

/// One fixed-rate phase.
#[derive(Debug, Clone, Serialize)]
pub struct FixedRate {
    /// Controller rate.
    pub rate_hz: f64,
    /// Cycles run.
    pub cycles: u64,
    /// Periods skipped.
    pub overruns: u64,
    /// `overruns / (cycles + overruns)`, percent.
    pub overrun_percent: f64,
    /// The same for the OS-floor probe: what the machine allowed at this rate.
    pub os_floor_overrun_percent: f64,
    /// Controller wake-up lateness (actual − programmed deadline).
    pub wakeup: Percentiles,
    /// The OS-floor probe's wake-up lateness, same rate and rules, same time.
    pub os_floor_wakeup: Percentiles,
    /// `wakeup.p99 / os_floor_wakeup.p99`.
    pub wakeup_p99_vs_floor: f64,
    /// `|start_k − start_{k−1} − T|` over consecutive cycles.
    pub period_error: Percentiles,
    /// Wake-up → reference published.
    pub compute: Percentiles,
    /// Setpoint publish → its use by the controller.
    pub setpoint_age: Percentiles,
    /// Reference published → taken in by the plant (includes the plant's sampling wait).
    pub hop_to_plant: Percentiles,
    /// Setpoint published → answering reference received (includes the wait for the next
    /// cycle, up to one period).
    pub end_to_end: Percentiles,
    /// Each phase of the controller's cycle, in order.
    pub phases: Vec<PhaseRow>,
}

/// One phase of the controller's cycle (`rg_ipc::messages::phase`), ns.
#[derive(Debug, Clone, Serialize)]
pub struct PhaseRow {
    /// Its name.
    pub phase: &'static str,
    /// Its duration.
    #[serde(flatten)]
    pub ns: Percentiles,
}

/// The cycle's phases of a run, in order (phases that never ran left out).
fn phase_rows(m: &live::Histograms) -> Vec<PhaseRow> {
    rg_ipc::messages::phase::NAMES
        .iter()
        .zip(&m.phases)
        .filter(|(_, h)| !h.is_empty())
        .map(|(&phase, h)| PhaseRow { phase, ns: h.percentiles() })
        .collect()
}

/// One live run of the in-situ comparison.
#[derive(Debug, Clone, Serialize)]
pub struct LiveCycle {
    /// Cycles run.
    pub cycles: u64,
    /// `overruns / (cycles + overruns)`, percent.
    pub overrun_percent: f64,
    /// Wake-up → reference published.
    pub compute: Percentiles,
    /// Its phases.
    pub phases: Vec<PhaseRow>,
}

/// `in_situ`: the live cycle against the same job's work in a hot loop (module docs).
#[derive(Debug, Clone, Serialize)]
pub struct InSitu {
    /// The controller's rate (the first fixed rate).
    pub rate_hz: f64,
    /// One monotonic-clock read in this process, ns (a stepping cycle makes nine).
    pub stamp_ns: f64,
    /// The hot loop before the live runs.
    pub hot_before: hot::Hot,
    /// The hot loop after them.
    pub hot_after: hot::Hot,
    /// The first fixed-rate phase: the controller sleeps to each deadline.
    pub sleeping: LiveCycle,
    /// The same job, the controller spinning to each deadline.
    pub spinning: LiveCycle,
    /// Spinning, with the warm-up (`controller.warm_up`).
    pub warmed: LiveCycle,
}

impl InSitu {
    /// The hot step's median, ns: the mean of the medians before and after.
    pub fn hot_step_ns(&self) -> f64 {
        0.5 * (self.hot_before.step.median_ns + self.hot_after.step.median_ns)
    }

    /// The hot cycle's median, ns, the same way.
    pub fn hot_cycle_ns(&self) -> f64 {
        0.5 * (self.hot_before.cycle.median_ns + self.hot_after.cycle.median_ns)
    }
}

/// The triggered phase.
#[derive(Debug, Clone, Serialize)]
pub struct Triggered {
    /// Setpoints answered.
    pub setpoints: u64,
    /// Setpoint's nominal stamp → answering reference received: the harness's own send
    /// lateness + processing + IPC.
    pub end_to_end: Percentiles,
    /// Wake-up → reference published.
    pub compute: Percentiles,
    /// The round trip hop by hop, from the setpoint's real send ([`hops`]), of the setpoints
    /// whose round trip no ping came within 50 µs of.
    pub hops: hops::HopPercentiles,
}

/// `baseline`.
#[derive(Debug, Clone, Serialize)]
pub struct Baseline {
    /// The OS-floor probe at the first fixed rate.
    pub os_floor_wakeup_ns: Percentiles,
    /// Raw iceoryx2 ping-pong round trip, interleaved with the triggered phase's setpoints:
    /// the pings no setpoint's round trip came within 50 µs of.
    pub ipc_floor_ns: Percentiles,
    /// The same hop by hop ([`hops`]: the echo's `take` is its receive, its `step` and
    /// `publish` are 0).
    pub ipc_floor_hops: hops::HopPercentiles,
}

/// `ratio`: the figures we are judged by.
#[derive(Debug, Clone, Serialize)]
pub struct Ratio {
    /// Controller wake-up p99 over the OS floor's, first fixed rate (target ≤ 1.1).
    pub wakeup_p99_vs_floor: f64,
    /// Triggered round trip p50 (from the setpoint's real send, as the floor's) over the IPC
    /// floor's.
    pub e2e_p50_vs_ipc_floor: f64,
    /// Triggered round trip p50 minus the IPC floor's p50: what the controller adds, ns.
    pub e2e_p50_minus_ipc_floor_ns: i64,
    /// The first fixed-rate phase's compute p50 over the hot step's median (`in_situ`; issue
    /// 34's goal ≤ 3).
    pub compute_p50_over_hot_step: f64,
    /// Its compute p99 over the hot step's median (goal ≤ 10).
    pub compute_p99_over_hot_step: f64,
    /// Its compute p50 over the hot whole cycle's median: what the live loop adds to the cycle.
    pub compute_p50_over_hot_cycle: f64,
    /// Its compute p99 over the hot whole cycle's median.
    pub compute_p99_over_hot_cycle: f64,
    /// The spinning run's compute p50 over the hot step's median.
    pub spinning_compute_p50_over_hot_step: f64,
    /// The warmed run's compute p50 over the hot step's median.
    pub warmed_compute_p50_over_hot_step: f64,
    /// The warmed run's compute p99 over the hot step's median.
    pub warmed_compute_p99_over_hot_step: f64,
}

/// `report.json` of a bench run.
#[derive(Debug, Clone, Serialize)]
pub struct BenchReport {
    /// Seconds per phase.
    pub duration_s: f64,
    /// The machine.
    pub machine: machine::Machine,
    /// What the controller was granted (first fixed-rate phase).
    pub granted: Option<Granted>,
    /// Why these numbers are not a real-time system's (empty: fit).
    pub conditions: Vec<String>,
    /// Fixed-rate phases by rate.
    pub fixed_rate: Vec<FixedRate>,
    /// Compute time per job and rate: the main job's fixed-rate phases, then each `--compare`
    /// job's, in the same run.
    pub compute_by_job: Vec<ComputeRow>,
    /// The triggered phase.
    pub triggered: Triggered,
    /// The live cycle against the hot step and cycle.
    pub in_situ: InSitu,
    /// Floors.
    pub baseline: Baseline,
    /// Ratios.
    pub ratio: Ratio,
    /// Files written, relative to the output directory.
    pub files: Vec<String>,
}

/// The floor's pings come once every `PING_PERIOD_STRETCH` setpoint periods: a little slower
/// than the setpoints, so that over 61 pings the ping's phase in the setpoint period sweeps
/// the whole period once, instead of sitting wherever the two clocks happened to start.
const PING_PERIOD_STRETCH: f64 = 1.0 + 1.0 / 61.0;

/// A triggered round trip and a ping closer than this to each other are both left out: on a
/// shared core each would wait on the other's tail (the controller's telemetry after its
/// notify, the pinger's receive).
const INTERLEAVE_GUARD_NS: u64 = 50_000;

fn ratio(a: u64, b: u64) -> f64 {
    if b == 0 {
        f64::NAN
    } else {
        a as f64 / b as f64
    }
}

/// The keys of a fixed-rate phase at `rate` for `duration` seconds.
fn fixed_rate(rate: f64, duration: &toml::Value) -> [(&'static str, &'static str, toml::Value); 4] {
    [
        ("controller", "rate_hz", toml::Value::Float(rate)),
        ("controller", "mode", toml::Value::String("open_loop".into())),
        ("harness", "lock_step", toml::Value::Boolean(false)),
        ("harness", "duration_s", duration.clone()),
    ]
}

/// Write a phase's config: `base` with `controller`/`harness` keys replaced.
pub(crate) fn phase_config(
    base: &Path,
    dir: &Path,
    name: &str,
    set: &[(&str, &str, toml::Value)],
) -> anyhow::Result<PathBuf> {
    let text = std::fs::read_to_string(base).with_context(|| format!("reading {}", base.display()))?;
    let mut doc: toml::Table = toml::from_str(&text).with_context(|| format!("parsing {}", base.display()))?;
    let base_dir = base.parent().unwrap_or(Path::new(".")).canonicalize().unwrap_or_default();
    if let Some(toml::Value::String(s)) = doc.get("scenario").cloned() {
        doc.insert("scenario".into(), toml::Value::String(base_dir.join(s).to_string_lossy().into_owned()));
    }
    for (table, key, value) in set {
        let t = doc.entry(table.to_string()).or_insert_with(|| toml::Value::Table(toml::Table::new()));
        if let toml::Value::Table(t) = t {
            t.insert(key.to_string(), value.clone());
        }
    }
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, toml::to_string(&doc)?).with_context(|| format!("writing {}", path.display()))?;
    Ok(path)
}

/// Write `<out>/<rel>/<name>.hgrm` and list it as `<rel>/<name>.hgrm`.
fn write_hgrm(out: &Path, rel: &str, files: &mut Vec<String>, name: &str, h: &LatencyHistogram) -> anyhow::Result<()> {
    let dir = out.join(rel);
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let path = dir.join(format!("{name}.hgrm"));
    std::fs::write(&path, h.hgrm_us()).with_context(|| format!("writing {}", path.display()))?;
    files.push(if rel.is_empty() { format!("{name}.hgrm") } else { format!("{rel}/{name}.hgrm") });
    Ok(())
}

/// Per-second p50/p99/max of the controller's wake-up lateness, for long runs.
fn intervals_csv(series: &[(u64, i64)]) -> String {
    let mut s = String::from("second,count,p50_ns,p99_ns,max_ns\n");
    let Some(&(t0, _)) = series.first() else { return s };
    let mut h = LatencyHistogram::new();
    let mut second = 0u64;
    for &(t, late) in series {
        let sec = (t - t0) / 1_000_000_000;
        if sec != second && !h.is_empty() {
            let p = h.percentiles();
            let _ = writeln!(s, "{second},{},{},{},{}", p.count, p.p50, p.p99, p.max);
            h = LatencyHistogram::new();
        }
        second = sec;
        h.record_signed(late);
    }
    if !h.is_empty() {
        let p = h.percentiles();
        let _ = writeln!(s, "{second},{},{},{},{}", p.count, p.p50, p.p99, p.max);
    }
    s
}

/// Run the whole suite and write its report into `opts.out`: the phases of the module docs,
/// one after the other, then the summary files.
pub fn run(opts: &BenchOptions) -> anyhow::Result<BenchReport> {
    check_options(opts)?;
    let base = rg_config::SystemConfig::load(&opts.config)?;
    std::fs::create_dir_all(&opts.out).with_context(|| format!("creating {}", opts.out.display()))?;
    let machine = machine::Machine::probe();
    let mut suite = Suite { opts, base: &base, files: Vec::new(), curves: Vec::new(), compute_by_job: Vec::new() };
    let hot_before = hot::measure(&base, HOT_ROUNDS, HOT_STEPS)?;
    let fixed = suite.fixed_rate()?;
    let spinning = suite.spinning(false)?;
    let warmed = suite.spinning(true)?;
    let hot_after = hot::measure(&base, HOT_ROUNDS, HOT_STEPS)?;
    let in_situ = InSitu {
        rate_hz: opts.rates_hz[0],
        stamp_ns: rg_rt::clock::stamp_cost_ns(),
        hot_before,
        hot_after,
        sleeping: fixed.first_live.clone(),
        spinning,
        warmed,
    };
    suite.compare()?;
    let triggered = suite.triggered()?;
    suite.summarise(machine, fixed, triggered, in_situ)
}

/// The hot loop's rounds and steps a round ([`hot::measure`]): about 0.1 s for a 7-joint pose
/// job.
const HOT_ROUNDS: usize = 51;
const HOT_STEPS: usize = 1000;

/// A run's figures for [`InSitu`].
fn live_cycle(rep: &live::LiveReport, m: &live::Histograms) -> LiveCycle {
    let total = rep.cycles + rep.overruns;
    LiveCycle {
        cycles: rep.cycles,
        overrun_percent: if total == 0 { 0.0 } else { 100.0 * rep.overruns as f64 / total as f64 },
        compute: m.compute.percentiles(),
        phases: phase_rows(m),
    }
}

fn check_options(opts: &BenchOptions) -> anyhow::Result<()> {
    if !(opts.duration_s.is_finite() && opts.duration_s > 0.0) {
        bail!("--duration must be > 0 s, got {}", opts.duration_s);
    }
    if opts.rates_hz.iter().any(|r| !(r.is_finite() && *r > 0.0 && *r <= rg_config::system::MAX_RATE_HZ)) {
        bail!("--rate must be > 0 and ≤ {} Hz", rg_config::system::MAX_RATE_HZ);
    }
    if opts.rates_hz.is_empty() {
        bail!("at least one --rate");
    }
    Ok(())
}

/// A bench run in progress: what every phase adds to.
struct Suite<'a> {
    opts: &'a BenchOptions,
    /// The main job's configuration.
    base: &'a rg_config::SystemConfig,
    /// The files written, relative to `opts.out`.
    files: Vec<String>,
    /// The percentile curves to plot, in order.
    curves: Vec<(String, LatencyHistogram)>,
    /// Compute time per job and rate.
    compute_by_job: Vec<ComputeRow>,
}

/// What the fixed-rate phases measured.
struct FixedPhases {
    /// One row per rate.
    rows: Vec<FixedRate>,
    /// What the first phase's controller was granted.
    granted: Option<Granted>,
    /// The first phase's wake-up lateness per cycle, and the OS-floor probe's beside it.
    series: Vec<(u64, i64)>,
    probe_series: Vec<(u64, i64)>,
    /// The first phase's cycle, for [`InSitu`].
    first_live: LiveCycle,
}

/// What the triggered phase and the IPC floor interleaved with it measured.
struct TriggeredPhase {
    histograms: live::Histograms,
    hops: hops::Hops,
    floor_hops: hops::Hops,
}

impl Suite<'_> {
    fn live_opts(&self, config: PathBuf, dir: &str, instance: String) -> live::LiveOptions {
        live::LiveOptions {
            config,
            out: self.opts.out.join(dir),
            duration_s: Some(self.opts.duration_s),
            instance: Some(instance),
            bin_dir: self.opts.bin_dir.clone(),
            attach: false,
            remote: false,
            inject: None,
            stream: live::StreamOptions::default(),
        }
    }

    /// Run phase `name`: the job `config` with `keys` set, live.
    fn phase(&self, config: &Path, name: &str, keys: &[(&str, &str, toml::Value)]) -> anyhow::Result<live::Finished> {
        let cfg = phase_config(config, &self.opts.out, name, keys)?;
        live::run_recorded(&self.live_opts(cfg, name, format!("{}_{name}", self.opts.instance)))
    }

    fn write_hgrm(&mut self, rel: &str, name: &str, h: &LatencyHistogram) -> anyhow::Result<()> {
        write_hgrm(&self.opts.out, rel, &mut self.files, name, h)
    }

    fn compute_row(&mut self, finished: &live::Finished, rate_hz: f64, compute: &LatencyHistogram) {
        let cfg = &finished.config;
        self.compute_by_job.push(ComputeRow {
            scenario: finished.report.scenario.clone(),
            shape: format!("N = {}, M = {}", cfg.scenario.joints(), cfg.scenario.task_dim()),
            rate_hz,
            cycles: finished.report.cycles,
            compute: compute.percentiles(),
        });
    }

    /// Phase 1: the main job clocked at each rate, the OS-floor probe alongside.
    fn fixed_rate(&mut self) -> anyhow::Result<FixedPhases> {
        let (opts, c) = (self.opts, &self.base.controller);
        let d = toml::Value::Float(opts.duration_s);
        let mut phases = FixedPhases {
            rows: Vec::new(),
            granted: None,
            series: Vec::new(),
            probe_series: Vec::new(),
            first_live: LiveCycle {
                cycles: 0,
                overrun_percent: 0.0,
                compute: Percentiles::default(),
                phases: Vec::new(),
            },
        };
        for (i, &rate) in opts.rates_hz.iter().enumerate() {
            let name = format!("fixed_{rate:.0}hz");
            eprintln!("rg-harness bench: phase {name} ({:.0} s) …", opts.duration_s);
            let probe = probe::Probe::start(rate, c.cpu, c.fifo_priority, c.lock_memory, opts.duration_s);
            let finished = self.phase(&opts.config, &name, &fixed_rate(rate, &d))?;
            let floor = probe.finish();
            let m = live::histograms(&finished.config, &finished.recording);
            for (q, h) in [
                ("wakeup", &m.wakeup),
                ("os_floor_wakeup", &floor.wakeup),
                ("period_error", &m.period_error),
                ("compute", &m.compute),
                ("setpoint_age", &m.setpoint_age),
                ("hop_to_plant", &m.reference_to_plant),
                ("end_to_end", &m.end_to_end),
            ] {
                self.write_hgrm(&name, q, h)?;
            }
            self.compute_row(&finished, rate, &m.compute);
            phases.rows.push(fixed_rate_row(rate, &finished.report, &m, &floor));
            if i == 0 {
                phases.first_live = live_cycle(&finished.report, &m);
            }
            self.curves.push((format!("controller wake-up {rate:.0} Hz"), m.wakeup));
            self.curves.push((format!("OS floor {rate:.0} Hz"), floor.wakeup));
            if i == 0 {
                phases.granted = finished.granted;
                let mut t: Vec<_> =
                    finished.recording.telemetry.iter().filter(|t| t.status & status::SHUTDOWN == 0).collect();
                t.sort_by_key(|t| t.cycle);
                phases.series = t.iter().map(|t| (t.cycle_start_ns, t.wakeup_lateness_ns)).collect();
                phases.probe_series = floor.series;
            }
        }
        Ok(phases)
    }

    /// In situ: the first fixed-rate phase again, the controller spinning to each deadline,
    /// with the warm-up when `warm`.
    fn spinning(&mut self, warm: bool) -> anyhow::Result<LiveCycle> {
        let opts = self.opts;
        let rate = opts.rates_hz[0];
        let name = format!("fixed_{rate:.0}hz_{}", if warm { "warmed" } else { "spinning" });
        eprintln!("rg-harness bench: phase {name} ({:.0} s, the controller spinning) …", opts.duration_s);
        let d = toml::Value::Float(opts.duration_s);
        let mut keys = fixed_rate(rate, &d).to_vec();
        let spin_us = (1e6 / rate).ceil() as i64 - 1;
        keys.push(("controller", "spin_us", toml::Value::Integer(spin_us.max(0))));
        keys.push(("controller", "fifo_priority", toml::Value::Integer(0)));
        keys.push(("controller", "warm_up", toml::Value::Boolean(warm)));
        let finished = self.phase(&opts.config, &name, &keys)?;
        let m = live::histograms(&finished.config, &finished.recording);
        self.write_hgrm(&name, "compute", &m.compute)?;
        Ok(live_cycle(&finished.report, &m))
    }

    /// Phase 3: each `--compare` job clocked at the same rates, for its compute time.
    fn compare(&mut self) -> anyhow::Result<()> {
        let opts = self.opts;
        let d = toml::Value::Float(opts.duration_s);
        for (j, other) in opts.compare.iter().enumerate() {
            for &rate in &opts.rates_hz {
                let name = format!("compare{}_{rate:.0}hz", j + 1);
                eprintln!("rg-harness bench: phase {name} ({}, {:.0} s) …", other.display(), opts.duration_s);
                let finished = self.phase(other, &name, &fixed_rate(rate, &d))?;
                let m = live::histograms(&finished.config, &finished.recording);
                self.write_hgrm(&name, "compute", &m.compute)?;
                self.compute_row(&finished, rate, &m.compute);
            }
        }
        Ok(())
    }

    /// Phase 2: the controller triggered by setpoints, and the IPC floor's echo pinged in the
    /// same seconds.
    fn triggered(&mut self) -> anyhow::Result<TriggeredPhase> {
        let opts = self.opts;
        eprintln!("rg-harness bench: phase triggered, with the IPC floor interleaved ({:.0} s) …", opts.duration_s);
        let keys = [
            ("controller", "mode", toml::Value::String("triggered".into())),
            ("harness", "lock_step", toml::Value::Boolean(false)),
            ("harness", "duration_s", toml::Value::Float(opts.duration_s)),
        ];
        // Setpoints at the configured rate (not back to back): the controller is asleep when each
        // arrives, as it is next to a real setpoint source, and as the echo is for the floor.
        // The floor's echo answers pings in the same seconds (interleaved, see `floor`).
        let floor_instance = format!("{}_ipcfloor", opts.instance);
        let echo = self.start_echo(&floor_instance)?;
        let ping_period = Duration::from_secs_f64(PING_PERIOD_STRETCH / self.base.harness.setpoint_rate_hz);
        let stop = AtomicBool::new(false);
        let (triggered, pings) = std::thread::scope(|s| {
            let pinger = s.spawn(|| floor::ping_until(&floor_instance, ping_period, &stop));
            let triggered = self.phase(&opts.config, "triggered", &keys);
            stop.store(true, Ordering::Relaxed);
            let pings = pinger.join().unwrap_or_else(|_| Err(anyhow::anyhow!("the pinger thread panicked")));
            (triggered, pings)
        });
        echo.terminate();
        let _ = echo.wait(Duration::from_secs(5));
        let triggered = triggered?;
        let pings = pings.context("the IPC floor's pings")?;
        let histograms = live::histograms(&triggered.config, &triggered.recording);
        self.write_hgrm("triggered", "end_to_end", &histograms.end_to_end)?;
        self.write_hgrm("triggered", "compute", &histograms.compute)?;
        let trips = hops::trips_of_run(&triggered.recording);
        let hops = hops::Hops::of_trips(hops::apart(&trips, &pings, INTERLEAVE_GUARD_NS));
        let floor_hops = hops::Hops::of_trips(hops::apart(&pings, &trips, INTERLEAVE_GUARD_NS));
        self.write_hgrm("", "ipc_floor", &floor_hops.round_trip)?;
        self.write_hgrm("triggered", "round_trip", &hops.round_trip)?;
        Ok(TriggeredPhase { histograms, hops, floor_hops })
    }

    /// The IPC floor's echo process (`rg-harness echo`), under the same guard as a run's
    /// children: stopped if the bench leaves early.
    fn start_echo(&self, instance: &str) -> anyhow::Result<live::Guard> {
        let exe = std::env::current_exe().context("locating rg-harness")?;
        let mut cmd = Command::new(exe);
        cmd.args(["echo", "--instance", instance]);
        if let Some(cpu) = self.base.controller.cpu {
            // The controller's pinning rule, so the floor's wake-ups cross the same cores.
            cmd.args(["--cpu", &cpu.to_string()]);
        }
        live::Guard::start("rg-harness echo", cmd).context("starting the echo process")
    }

    /// The ratios, the plots and `report.json`.
    fn summarise(
        mut self,
        machine: machine::Machine,
        fixed: FixedPhases,
        triggered: TriggeredPhase,
        in_situ: InSitu,
    ) -> anyhow::Result<BenchReport> {
        let out = &self.opts.out;
        let TriggeredPhase { histograms: tm, hops: trig_hops, floor_hops } = triggered;
        let e2e = tm.end_to_end.percentiles();
        let round_trip = trig_hops.round_trip.percentiles();
        let rtt = floor_hops.round_trip.clone();
        let ipc = rtt.percentiles();
        let first = fixed.rows.first().context("no fixed-rate phase")?;
        let ratio = Ratio {
            wakeup_p99_vs_floor: first.wakeup_p99_vs_floor,
            e2e_p50_vs_ipc_floor: ratio(round_trip.p50, ipc.p50),
            e2e_p50_minus_ipc_floor_ns: round_trip.p50 as i64 - ipc.p50 as i64,
            compute_p50_over_hot_step: in_situ.sleeping.compute.p50 as f64 / in_situ.hot_step_ns(),
            compute_p99_over_hot_step: in_situ.sleeping.compute.p99 as f64 / in_situ.hot_step_ns(),
            compute_p50_over_hot_cycle: in_situ.sleeping.compute.p50 as f64 / in_situ.hot_cycle_ns(),
            compute_p99_over_hot_cycle: in_situ.sleeping.compute.p99 as f64 / in_situ.hot_cycle_ns(),
            spinning_compute_p50_over_hot_step: in_situ.spinning.compute.p50 as f64 / in_situ.hot_step_ns(),
            warmed_compute_p50_over_hot_step: in_situ.warmed.compute.p50 as f64 / in_situ.hot_step_ns(),
            warmed_compute_p99_over_hot_step: in_situ.warmed.compute.p99 as f64 / in_situ.hot_step_ns(),
        };
        let baseline = Baseline {
            os_floor_wakeup_ns: first.os_floor_wakeup,
            ipc_floor_ns: ipc,
            ipc_floor_hops: floor_hops.percentiles(),
        };
        self.curves.push(("triggered round trip".into(), trig_hops.round_trip.clone()));
        self.curves.push(("IPC floor (ping-pong)".into(), rtt));

        std::fs::write(out.join("wakeup_intervals.csv"), intervals_csv(&fixed.series))?;
        self.files.push("wakeup_intervals.csv".into());
        plot::percentiles(&self.curves, &out.join("percentiles.png"))?;
        self.files.push("percentiles.png".into());
        plot::timeseries(&fixed.series, &fixed.probe_series, &out.join("wakeup_timeseries.png"))?;
        self.files.push("wakeup_timeseries.png".into());
        self.files.push("report.json".into());

        let report = BenchReport {
            duration_s: self.opts.duration_s,
            conditions: machine.conditions(fixed.granted),
            machine,
            granted: fixed.granted,
            fixed_rate: fixed.rows,
            compute_by_job: self.compute_by_job,
            triggered: Triggered {
                setpoints: e2e.count,
                end_to_end: e2e,
                compute: tm.compute.percentiles(),
                hops: trig_hops.percentiles(),
            },
            in_situ,
            baseline,
            ratio,
            files: self.files,
        };
        std::fs::write(out.join("report.json"), serde_json::to_string_pretty(&report)? + "\n")?;
        Ok(report)
    }
}

/// One fixed-rate phase's row: the run's figures beside the OS floor's.
fn fixed_rate_row(rate_hz: f64, rep: &live::LiveReport, m: &live::Histograms, floor: &probe::ProbeResult) -> FixedRate {
    let total = rep.cycles + rep.overruns;
    let probe_total = floor.series.len() as u64 + floor.overruns;
    FixedRate {
        rate_hz,
        cycles: rep.cycles,
        overruns: rep.overruns,
        overrun_percent: if total == 0 { 0.0 } else { 100.0 * rep.overruns as f64 / total as f64 },
        os_floor_overrun_percent: if probe_total == 0 {
            0.0
        } else {
            100.0 * floor.overruns as f64 / probe_total as f64
        },
        wakeup: m.wakeup.percentiles(),
        os_floor_wakeup: floor.wakeup.percentiles(),
        wakeup_p99_vs_floor: ratio(m.wakeup.percentiles().p99, floor.wakeup.percentiles().p99),
        period_error: m.period_error.percentiles(),
        compute: m.compute.percentiles(),
        setpoint_age: m.setpoint_age.percentiles(),
        hop_to_plant: m.reference_to_plant.percentiles(),
        end_to_end: m.end_to_end.percentiles(),
        phases: phase_rows(m),
    }
}

/// The console table.
pub fn table(r: &BenchReport) -> String {
    let mut s = String::new();
    let us = |v: u64| v as f64 / 1e3;
    let _ = writeln!(
        s,
        "{} · {} cores · kernel {} · {:.0} s per phase",
        r.machine.cpu_model, r.machine.cores, r.machine.kernel, r.duration_s
    );
    let _ = writeln!(s, "{:<46} {:>9} {:>9} {:>9} {:>9} {:>9}", "µs", "p50", "p99", "p99.9", "max", "count");
    let mut row = |name: String, p: &Percentiles| {
        let _ = writeln!(
            s,
            "{:<46} {:>9.1} {:>9.1} {:>9.1} {:>9.1} {:>9}",
            name,
            us(p.p50),
            us(p.p99),
            us(p.p999),
            us(p.max),
            p.count
        );
    };
    for f in &r.fixed_rate {
        row(format!("{:.0} Hz wake-up lateness", f.rate_hz), &f.wakeup);
        row(format!("{:.0} Hz OS floor (probe)", f.rate_hz), &f.os_floor_wakeup);
        row(format!("{:.0} Hz period error", f.rate_hz), &f.period_error);
        row(format!("{:.0} Hz compute", f.rate_hz), &f.compute);
        row(format!("{:.0} Hz setpoint age", f.rate_hz), &f.setpoint_age);
        row(format!("{:.0} Hz reference → plant", f.rate_hz), &f.hop_to_plant);
        row(format!("{:.0} Hz end-to-end (incl. cycle wait)", f.rate_hz), &f.end_to_end);
    }
    if r.compute_by_job.iter().any(|c| c.scenario != r.compute_by_job[0].scenario) {
        for c in &r.compute_by_job {
            row(format!("{:.0} Hz compute {} ({})", c.rate_hz, c.scenario, c.shape), &c.compute);
        }
    }
    row("triggered end-to-end (from the nominal stamp)".into(), &r.triggered.end_to_end);
    row("triggered compute".into(), &r.triggered.compute);
    row("IPC floor (ping-pong round trip, interleaved)".into(), &r.baseline.ipc_floor_ns);
    let _ = writeln!(s, "round trip by hop, p50 / p99 µs         triggered           IPC floor");
    let (t, f) = (&r.triggered.hops, &r.baseline.ipc_floor_hops);
    for (name, a, b) in [
        ("harness sends late (not in the trip)", &t.send_lateness, &f.send_lateness),
        ("sent → controller wakes", &t.wake, &f.wake),
        ("wake → inputs taken in", &t.take, &f.take),
        ("inputs taken in → step done", &t.step, &f.step),
        ("step done → published", &t.publish, &f.publish),
        ("published → harness has it", &t.r#return, &f.r#return),
        ("round trip", &t.round_trip, &f.round_trip),
    ] {
        let _ = writeln!(
            s,
            "  {:<37} {:>8.1} / {:<8.1} {:>8.1} / {:<8.1}",
            name,
            us(a.p50),
            us(a.p99),
            us(b.p50),
            us(b.p99)
        );
    }
    for f in &r.fixed_rate {
        let _ = writeln!(
            s,
            "{:.0} Hz: overruns {} of {} periods ({:.3} %; the probe's {:.3} %), wake-up p99 / floor p99 = {:.2}",
            f.rate_hz,
            f.overruns,
            f.cycles + f.overruns,
            f.overrun_percent,
            f.os_floor_overrun_percent,
            f.wakeup_p99_vs_floor
        );
    }
    in_situ_table(&mut s, r);
    let _ = writeln!(
        s,
        "triggered round trip p50 / IPC floor p50 = {:.2} (controller adds {:.1} µs)",
        r.ratio.e2e_p50_vs_ipc_floor,
        r.ratio.e2e_p50_minus_ipc_floor_ns as f64 / 1e3
    );
    if r.conditions.is_empty() {
        let _ = write!(s, "conditions: fit for real-time figures");
    } else {
        let _ = write!(s, "conditions (read the figures as ratios only):");
        for c in &r.conditions {
            let _ = write!(s, "\n  - {c}");
        }
    }
    s
}

/// The console's in-situ lines: the hot figures, each phase sleeping and spinning, the ratios.
fn in_situ_table(s: &mut String, r: &BenchReport) {
    let i = &r.in_situ;
    let _ = writeln!(
        s,
        "in situ at {:.0} Hz, ns: hot step median {:.0} (before {:.0}, after {:.0}; min {:.0}) · hot cycle median {:.0} · a stamp {:.0}",
        i.rate_hz,
        i.hot_step_ns(),
        i.hot_before.step.median_ns,
        i.hot_after.step.median_ns,
        i.hot_before.step.min_ns.min(i.hot_after.step.min_ns),
        i.hot_cycle_ns(),
        i.stamp_ns
    );
    let _ = writeln!(s, "  {:<12} {:>20} {:>20} {:>20}", "phase", "sleeping p50 / p99", "spinning", "warmed up");
    let find = |rows: &[PhaseRow], name: &str| rows.iter().find(|p| p.phase == name).map(|p| p.ns);
    let mut line = |name: &str, a: Option<Percentiles>, b: Option<Percentiles>, c: Option<Percentiles>| {
        let cell = |p: Option<Percentiles>| p.map_or("—".to_string(), |p| format!("{} / {}", p.p50, p.p99));
        let _ = writeln!(s, "  {:<12} {:>20} {:>20} {:>20}", name, cell(a), cell(b), cell(c));
    };
    for name in rg_ipc::messages::phase::NAMES {
        line(name, find(&i.sleeping.phases, name), find(&i.spinning.phases, name), find(&i.warmed.phases, name));
    }
    line("compute", Some(i.sleeping.compute), Some(i.spinning.compute), Some(i.warmed.compute));
    let hp = &i.hot_before.cycle_phases;
    let _ = writeln!(
        s,
        "  hot cycle's own phases p50 / p99: target {} / {} · step {} / {} · limits {} / {}",
        hp[0].p50, hp[0].p99, hp[1].p50, hp[1].p99, hp[2].p50, hp[2].p99
    );
    let _ = writeln!(
        s,
        "compute p50 / hot step = {:.1}, p99 / hot step = {:.1} (goals ≤ 3 and ≤ 10); p50, p99 / hot cycle = {:.1}, {:.1}; spinning p50 / hot step = {:.1}; warmed up p50, p99 / hot step = {:.1}, {:.1}",
        r.ratio.compute_p50_over_hot_step,
        r.ratio.compute_p99_over_hot_step,
        r.ratio.compute_p50_over_hot_cycle,
        r.ratio.compute_p99_over_hot_cycle,
        r.ratio.spinning_compute_p50_over_hot_step,
        r.ratio.warmed_compute_p50_over_hot_step,
        r.ratio.warmed_compute_p99_over_hot_step
    );
}
