//! The black-box recorder around the cycle: the loop records every cycle into a preallocated
//! [`BlackBox`] (`rg_cycle::recording`), and a recording is written to a file on a latched
//! fault, on request (SIGUSR1) and when the controller stops.
//!
//! **Never from inside the cycle.** Writing a few megabytes takes milliseconds to seconds, and
//! after a fault the arm still needs its cycles (it brakes and holds). So:
//! * *fault and request*: written by a **helper thread**. The recorder owns two boxes; on a
//!   trigger the cycle hands the full one to the writer through a wait-free single-producer
//!   queue (`heapless::spsc`: a pointer moves, nothing is allocated, locked or signalled) and
//!   records on into the other; the writer writes the file, clears the box and hands it back.
//!   The writer looks for work every [`WRITER_POLL`], so the cycle never wakes it. A trigger
//!   while the writer still holds the spare box waits until the box is back (the cycle records
//!   on meanwhile, so the recording still ends after the trigger).
//! * *SIGTERM/SIGINT*: written **after the loop** by the main thread ([`Recorder::finish`]),
//!   once the arm has braked to rest and the last reference is out: nothing is left to disturb,
//!   and the recording holds the whole stop.
//!
//! Files are `rg-<instance>-<unix ms>-<reason>.rgbb` in the recording directory, written under
//! a temporary name and renamed, so a reader never sees half a file.
use std::io::{self, BufWriter};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use heapless::spsc::{Consumer, Producer, Queue};
use rg_core::kinematics::Kinematics;
use rg_core::objective::Objective;
use rg_cycle::cycle::Controller;
use rg_cycle::recording::{reason, BlackBox, Provenance};
use rg_ipc::messages::fault;
use rg_ipc::{JointReference, JointState, Setpoint};
use rg_rt::clock::monotonic_ns;

/// How often the writer thread looks for a box to write.
pub const WRITER_POLL: Duration = Duration::from_millis(20);

/// A full box on its way to the writer.
struct Dump {
    black_box: Box<BlackBox>,
    reason: u32,
    fault: u32,
    at_ns: u64,
}

/// Queues with room for three: more than the two boxes that exist, so an enqueue never fails.
type DumpQueue = Queue<Dump, 4>;
type ReturnQueue = Queue<Box<BlackBox>, 4>;

/// Where and what the recordings say of themselves.
#[derive(Debug, Clone)]
pub struct Target {
    /// The directory.
    pub dir: PathBuf,
    /// Configuration and instance (see [`Provenance`]).
    pub origin: Provenance,
    /// The controller's `(N, M)`.
    pub shape: (usize, usize),
}

/// What the writer did.
#[derive(Debug, Default)]
struct Counts {
    stop: AtomicBool,
    written: AtomicU64,
    failed: AtomicU64,
}

/// The recorder (see the module docs).
pub struct Recorder {
    active: Box<BlackBox>,
    spare: Option<Box<BlackBox>>,
    pending: Option<(u32, u32)>,
    last_fault: u32,
    to_writer: Producer<'static, Dump>,
    from_writer: Consumer<'static, Box<BlackBox>>,
    counts: Arc<Counts>,
    writer: Option<JoinHandle<()>>,
    target: Arc<Target>,
}

impl Recorder {
    /// Two boxes of `cycles` cycles each and the writer thread (start-up: allocates).
    pub fn start(cycles: usize, target: Target) -> io::Result<Self> {
        std::fs::create_dir_all(&target.dir)?;
        let target = Arc::new(target);
        // Leaked once per recorder: the queues' two ends live on two threads for the whole run.
        let (to_writer, dumps) = Box::leak(Box::new(DumpQueue::new())).split();
        let (returns, from_writer) = Box::leak(Box::new(ReturnQueue::new())).split();
        let counts = Arc::new(Counts::default());
        let writer = {
            let (counts, target) = (Arc::clone(&counts), Arc::clone(&target));
            std::thread::Builder::new()
                .name("rg-recorder".into())
                .spawn(move || write_loop(dumps, returns, &counts, &target))?
        };
        Ok(Self {
            active: Box::new(BlackBox::new(cycles)),
            spare: Some(Box::new(BlackBox::new(cycles))),
            pending: None,
            last_fault: fault::NONE,
            to_writer,
            from_writer,
            counts,
            writer: Some(writer),
            target,
        })
    }

    /// Before a cycle's setpoints are offered: take the spare box back if the writer is done
    /// with it, and snapshot the controller at a segment's start.
    #[inline]
    pub fn before_offers<K, O, const N: usize, const M: usize, const R: usize>(
        &mut self,
        controller: &Controller<K, O, N, M, R>,
    ) where
        K: Kinematics<N, M>,
        O: Objective<N, K::Data>,
    {
        if self.spare.is_none() {
            self.spare = self.from_writer.dequeue();
        }
        if self.active.snapshot_due() {
            self.active.snapshot(controller);
        }
    }

    /// A setpoint offered (see [`BlackBox::offer`]).
    #[inline]
    pub fn offer(&mut self, sp: &Setpoint, origin: u128, now_ns: u64) {
        self.active.offer(sp, origin, now_ns);
    }

    /// Write a recording (reason request) as soon as a box is free: what SIGUSR1 asks for.
    pub fn request(&mut self) {
        self.pending.get_or_insert((reason::REQUEST, self.last_fault));
    }

    /// The loop asked the controller to stop.
    pub fn stop(&mut self) {
        self.active.stop();
    }

    /// After the cycle published `reference`: record it; a fault that latched (`fault` changed
    /// from none) or a request (`requested`) hands the box to the writer.
    #[inline]
    pub fn after_cycle(
        &mut self,
        now_ns: u64,
        skipped: u64,
        state: Option<&JointState>,
        reference: &JointReference,
        requested: bool,
    ) {
        self.active.cycle(now_ns, skipped, state, reference);
        let latched = reference.fault != fault::NONE && self.last_fault == fault::NONE;
        self.last_fault = reference.fault;
        if self.pending.is_none() {
            if latched {
                self.pending = Some((reason::FAULT, reference.fault));
            } else if requested {
                self.pending = Some((reason::REQUEST, reference.fault));
            }
        }
        self.hand_over(now_ns);
    }

    fn hand_over(&mut self, now_ns: u64) {
        let Some((reason, fault)) = self.pending else { return };
        let Some(mut full) = self.spare.take() else { return };
        core::mem::swap(&mut self.active, &mut full);
        match self.to_writer.enqueue(Dump { black_box: full, reason, fault, at_ns: now_ns }) {
            Ok(()) => self.pending = None,
            // Cannot happen (room for three, two boxes exist): keep recording into the full one.
            Err(d) => self.spare = Some(core::mem::replace(&mut self.active, d.black_box)),
        }
    }

    /// After the loop: write the active box (reason shutdown, the latched `fault`) on this
    /// thread, let the writer finish what it holds, stop it. Returns the recordings written
    /// and those that failed.
    pub fn finish(self, fault: u32) -> (u64, u64) {
        let Recorder { active, counts, writer, target, .. } = self;
        if active.cycles() > 0 {
            let d = Dump { black_box: active, reason: reason::SHUTDOWN, fault, at_ns: monotonic_ns() };
            write_one(&d, &counts, &target);
        }
        counts.stop.store(true, Ordering::Release);
        if let Some(w) = writer {
            let _ = w.join();
        }
        (counts.written.load(Ordering::Acquire), counts.failed.load(Ordering::Acquire))
    }
}

/// The writer thread: write what comes, hand the boxes back cleared; after `stop`, the rest.
fn write_loop(
    mut dumps: Consumer<'static, Dump>,
    mut returns: Producer<'static, Box<BlackBox>>,
    counts: &Counts,
    target: &Target,
) {
    loop {
        let stopping = counts.stop.load(Ordering::Acquire);
        while let Some(mut d) = dumps.dequeue() {
            write_one(&d, counts, target);
            d.black_box.clear();
            let _ = returns.enqueue(d.black_box);
        }
        if stopping {
            return;
        }
        std::thread::sleep(WRITER_POLL);
    }
}

fn write_one(d: &Dump, counts: &Counts, target: &Target) {
    let unix_ms = SystemTime::now().duration_since(UNIX_EPOCH).map_or(0, |t| t.as_millis());
    let name = match d.reason {
        reason::FAULT => format!("rg-{}-{unix_ms}-fault-{}.rgbb", target.origin.instance, fault::name(d.fault)),
        r => format!("rg-{}-{unix_ms}-{}.rgbb", target.origin.instance, reason::name(r)),
    };
    let path = target.dir.join(name);
    match write_file(d, target, &path) {
        Ok(cycles) => {
            counts.written.fetch_add(1, Ordering::AcqRel);
            eprintln!("rg-controller: recorded {cycles} cycles ({}) to {}", reason::name(d.reason), path.display());
        }
        Err(e) => {
            counts.failed.fetch_add(1, Ordering::AcqRel);
            eprintln!("rg-controller: warning: recording to {} failed: {e}", path.display());
        }
    }
}

fn write_file(d: &Dump, target: &Target, path: &Path) -> anyhow::Result<u64> {
    let tmp = path.with_extension("rgbb.part");
    let mut out = BufWriter::new(std::fs::File::create(&tmp)?);
    let window = d.black_box.write(&mut out, target.shape, d.reason, d.fault, d.at_ns, &target.origin)?;
    out.into_inner().map_err(|e| e.into_error())?.sync_all()?;
    std::fs::rename(&tmp, path)?;
    Ok(window.cycles.1 - window.cycles.0)
}
