//! Machine facts for a benchmark report, and the conditions that make its numbers unfit.
use serde::Serialize;

use crate::live::Granted;

/// What the machine is.
#[derive(Debug, Clone, Serialize)]
pub struct Machine {
    /// `/proc/cpuinfo` model name.
    pub cpu_model: String,
    /// Online CPUs.
    pub cores: usize,
    /// `uname -r`.
    pub kernel: String,
    /// The CPU reports a hypervisor (a virtual machine).
    pub virtual_machine: bool,
    /// `/sys/devices/system/cpu/isolated` (empty: no core isolated).
    pub isolated_cpus: String,
    /// cpufreq governor of cpu0 (`None`: no frequency scaling interface).
    pub cpufreq_governor: Option<String>,
    /// Whether `cyclictest` (rt-tests) is installed.
    pub cyclictest: bool,
}

fn read(path: &str) -> Option<String> {
    std::fs::read_to_string(path).ok().map(|s| s.trim().to_owned())
}

impl Machine {
    /// Probe this machine.
    pub fn probe() -> Self {
        let cpuinfo = read("/proc/cpuinfo").unwrap_or_default();
        let cpu_model = cpuinfo
            .lines()
            .find(|l| l.starts_with("model name"))
            .and_then(|l| l.split_once(':'))
            .map_or_else(|| "unknown".into(), |(_, v)| v.trim().to_owned());
        let virtual_machine =
            cpuinfo.lines().any(|l| l.starts_with("flags") && l.split_whitespace().any(|f| f == "hypervisor"));
        let cyclictest =
            std::env::var_os("PATH").is_some_and(|p| std::env::split_paths(&p).any(|d| d.join("cyclictest").is_file()));
        Self {
            cpu_model,
            cores: std::thread::available_parallelism().map_or(1, |n| n.get()),
            kernel: read("/proc/sys/kernel/osrelease").unwrap_or_else(|| "unknown".into()),
            virtual_machine,
            isolated_cpus: read("/sys/devices/system/cpu/isolated").unwrap_or_default(),
            cpufreq_governor: read("/sys/devices/system/cpu/cpu0/cpufreq/scaling_governor"),
            cyclictest,
        }
    }

    /// Why this machine's figures should not be read as a real-time system's: one short line
    /// each (empty: fit).
    pub fn conditions(&self, granted: Option<Granted>) -> Vec<String> {
        let mut c = Vec::new();
        match granted {
            Some(g) => {
                if !g.fifo {
                    c.push("the controller ran without SCHED_FIFO (not granted or not configured)".into());
                }
                if !g.pinned {
                    c.push("the controller was not pinned to one core".into());
                }
                if !g.memory_locked {
                    c.push("the controller's memory was not locked".into());
                }
            }
            None => c.push("what the controller was granted is unknown".into()),
        }
        if self.isolated_cpus.is_empty() {
            c.push("no core is isolated (isolcpus/nohz_full): the controller shares its core".into());
        }
        match self.cpufreq_governor.as_deref() {
            Some("performance") => {}
            Some(g) => c.push(format!("CPU frequency scaling is on (governor {g})")),
            None => {}
        }
        if self.virtual_machine {
            c.push("a virtual machine: the hypervisor can stall any core for milliseconds".into());
        }
        if self.cores <= 2 {
            c.push(format!("{} cores shared by the controller, plant, harness and probes", self.cores));
        }
        c
    }
}
