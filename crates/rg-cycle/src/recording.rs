//! The black box: the last seconds of every cycle's inputs and outputs, kept in preallocated
//! rings with a snapshot of the controller's state every segment, written to a file on demand,
//! and replayed bit for bit.
//!
//! **What is kept** ([`BlackBox`], all allocated at start-up, nothing in the cycle):
//! * per cycle an [`Entry`]: its time, the periods skipped before it, whether the loop asked the
//!   controller to stop before it, the joint state taken (if one came), the reference it
//!   published, and how many setpoints were offered before it;
//! * per setpoint offered an [`Offer`]: the setpoint as it arrived, its publisher and arrival
//!   time (refused ones too: a refusal is an input);
//! * at the start of every segment (a quarter of the ring) a snapshot of the controller's
//!   mutable state ([`rg_core::snapshot`]), taken before that cycle's setpoints are offered.
//!
//! **The window** a file holds ([`BlackBox::window`]) runs from the oldest snapshot whose cycles
//! and setpoints are all still in the rings to the newest cycle: between three quarters of the
//! ring and all of it. Replaying it ([`replay`]) builds a controller from the same
//! configuration, restores the snapshot, and runs [`Controller::offer`] and
//! [`Controller::cycle`] on the recorded inputs in their order: every reference must come out
//! equal, field by field and bit for bit (the loop's `inputs_ns`, `step_done_ns` and `publish_ns`
//! stamps apart).
//!
//! **The file** (native byte order; this is a debugging artefact for the machine that wrote it
//! and its kind, not an exchange format): the 8 bytes [`MAGIC`], a [`Header`], the
//! configuration's path, its text and the instance name (UTF-8, each padded to 8 bytes), the
//! snapshot's words, the entries, the offers.
use std::io::{self, Read, Write};
use std::path::Path;

use bytemuck::{Pod, Zeroable};
use rg_core::kinematics::Kinematics;
use rg_core::objective::Objective;
use rg_core::snapshot::{Reader, Snapshot, SnapshotError, Words};
use rg_ipc::time::Instant;
use rg_ipc::{JointReference, JointState, Setpoint, LAYOUT_VERSION};

use crate::cycle::Controller;

/// The first 8 bytes of a recording.
pub const MAGIC: [u8; 8] = *b"RGBBOX\0\x01";

/// The file format's version ([`Header::format_version`]; 2: the controller's snapshot keeps
/// the reference's change of step, for the jerk bound; 3: and the smooth target's motion; 4: and
/// its coordinates' shares of the bounds toward a goal at rest).
pub const FORMAT_VERSION: u32 = 4;

/// Words a snapshot may take (the 7-joint pose controller with a full stream needs about 1700).
pub const SNAPSHOT_WORDS: usize = 2048;

/// Snapshots kept: one per segment of a quarter ring, and one more so the oldest complete
/// window is never overwritten while the ring fills its last quarter.
const SLOTS: usize = 5;

/// Why a recording was written ([`Header::reason`]).
pub mod reason {
    /// A fault latched ([`super::Header::fault`] names it).
    pub const FAULT: u32 = 1;
    /// On request (SIGUSR1).
    pub const REQUEST: u32 = 2;
    /// The controller stopped (SIGINT/SIGTERM).
    pub const SHUTDOWN: u32 = 3;

    /// The name of a reason.
    pub fn name(code: u32) -> &'static str {
        match code {
            FAULT => "fault",
            REQUEST => "request",
            SHUTDOWN => "shutdown",
            _ => "unknown",
        }
    }
}

/// One cycle's inputs and output.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct Entry {
    /// The cycle's time (`CLOCK_MONOTONIC`, ns).
    pub now_ns: u64,
    /// Periods skipped before it.
    pub skipped: u64,
    /// Setpoints offered before it (the next ones in the recording's offers).
    pub offers: u32,
    /// [`Entry::HAS_STATE`], [`Entry::STOP`].
    pub flags: u32,
    /// The joint state taken (with [`Entry::HAS_STATE`]).
    pub state: JointState,
    /// The reference published.
    pub reference: JointReference,
}

impl Entry {
    /// A joint state was taken.
    pub const HAS_STATE: u32 = 1;
    /// The loop asked the controller to stop before this cycle (SIGTERM: braking).
    pub const STOP: u32 = 2;
}

/// One setpoint offered, as it arrived.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct Offer {
    /// The setpoint.
    pub setpoint: Setpoint,
    /// Its publisher's iceoryx2 id, low word first.
    pub origin: [u64; 2],
    /// When it was offered, ns.
    pub now_ns: u64,
}

impl Offer {
    /// The publisher id.
    pub fn origin(&self) -> u128 {
        u128::from(self.origin[0]) | u128::from(self.origin[1]) << 64
    }
}

/// What a recording says of itself.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct Header {
    /// [`FORMAT_VERSION`].
    pub format_version: u32,
    /// The contract's `LAYOUT_VERSION` of the messages inside.
    pub layout_version: u32,
    /// Joints `N` of the controller.
    pub joints: u32,
    /// Task coordinates `M`.
    pub task_dim: u32,
    /// Why it was written ([`reason`]).
    pub reason: u32,
    /// The latched fault code when written (0: none).
    pub fault: u32,
    /// When it was written (`CLOCK_MONOTONIC`, ns).
    pub written_ns: u64,
    /// Cycles in it.
    pub entries: u64,
    /// Setpoints offered in it.
    pub offers: u64,
    /// Words of the snapshot.
    pub snapshot_words: u64,
    /// Bytes of the configuration's path.
    pub config_path_len: u64,
    /// Bytes of the configuration's text.
    pub config_text_len: u64,
    /// Bytes of the instance name.
    pub instance_len: u64,
}

/// Where a recording came from: what a replay needs to build the same controller.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Provenance {
    /// The system configuration file, as the controller loaded it (absolute).
    pub config_path: String,
    /// Its text then (a replay refuses a file that changed since).
    pub config_text: String,
    /// The instance.
    pub instance: String,
}

/// What went wrong with a recording.
#[derive(Debug, thiserror::Error)]
pub enum RecordingError {
    /// Reading or writing the file.
    #[error("{0}")]
    Io(#[from] io::Error),
    /// Not a recording, or one of another format or contract version.
    #[error("not a reduced-gradient recording of format {FORMAT_VERSION}, layout {LAYOUT_VERSION}: {0}")]
    Format(&'static str),
    /// The rings held no complete window (the setpoints overflowed their ring, say).
    #[error("no complete window: no snapshot whose cycles and setpoints are all still recorded")]
    NoWindow,
    /// The recording is of another arm than the controller built for the replay.
    #[error("the recording is of {recorded:?} (joints, task); the configuration's controller has {controller:?}")]
    Shape {
        /// The recording's `(N, M)`.
        recorded: (usize, usize),
        /// The controller's.
        controller: (usize, usize),
    },
    /// The snapshot does not fit the controller built for the replay.
    #[error("the snapshot does not fit this controller: {0}")]
    Snapshot(SnapshotError),
}

/// A snapshot slot.
#[derive(Debug, Clone)]
struct Slot {
    /// Index of the first cycle after it, and of the first offer after it.
    cycle: u64,
    offer: u64,
    len: usize,
    words: Box<[u64]>,
}

/// A replayable span of a [`BlackBox`]: cycles `cycles.0..cycles.1`, offers from `offers.0` on,
/// starting from the snapshot in `slot`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Window {
    /// First and one-past-last cycle (absolute indices since the box was cleared).
    pub cycles: (u64, u64),
    /// First and one-past-last offer.
    pub offers: (u64, u64),
    slot: usize,
}

/// The rings (see the module docs). Allocated once; every method the cycle calls copies into
/// them and allocates nothing.
#[derive(Debug, Clone)]
pub struct BlackBox {
    entries: Box<[Entry]>,
    offers: Box<[Offer]>,
    slots: Box<[Slot]>,
    segment: u64,
    cycles: u64,
    offered: u64,
    /// Offers in the entries so far (the rest are pending for the next cycle).
    offers_in_entries: u64,
    snapshots: u64,
    stop_pending: bool,
}

impl BlackBox {
    /// Rings for the last `cycles` cycles (at least 4) and twice as many setpoints.
    pub fn new(cycles: usize) -> Self {
        let cycles = cycles.max(4);
        let slot = Slot { cycle: 0, offer: 0, len: 0, words: vec![0; SNAPSHOT_WORDS].into_boxed_slice() };
        Self {
            entries: vec![Entry::zeroed(); cycles].into_boxed_slice(),
            offers: vec![Offer::zeroed(); 2 * cycles].into_boxed_slice(),
            slots: vec![slot; SLOTS].into_boxed_slice(),
            segment: (cycles / 4) as u64,
            cycles: 0,
            offered: 0,
            offers_in_entries: 0,
            snapshots: 0,
            stop_pending: false,
        }
    }

    /// Cycles the ring holds.
    pub fn capacity(&self) -> usize {
        self.entries.len()
    }

    /// Forget everything (the allocation stays).
    pub fn clear(&mut self) {
        self.cycles = 0;
        self.offered = 0;
        self.offers_in_entries = 0;
        self.snapshots = 0;
        self.stop_pending = false;
    }

    /// Cycles recorded since the box was cleared.
    pub fn cycles(&self) -> u64 {
        self.cycles
    }

    fn newest_slot(&self) -> Option<&Slot> {
        self.snapshots.checked_sub(1).map(|i| &self.slots[i as usize % SLOTS])
    }

    /// Whether the next cycle starts a segment without a snapshot yet (call before its
    /// setpoints are offered).
    pub fn snapshot_due(&self) -> bool {
        self.cycles % self.segment == 0
            && self.offered == self.offers_in_entries
            && !self.stop_pending
            && self.newest_slot().is_none_or(|s| s.cycle != self.cycles)
    }

    /// Keep `state` as the snapshot the next cycle starts from. A state too large for
    /// [`SNAPSHOT_WORDS`] leaves the slot empty (that segment cannot be replayed from).
    pub fn snapshot<S: Snapshot>(&mut self, state: &S) {
        let slot = &mut self.slots[self.snapshots as usize % SLOTS];
        let mut w = Words::new(&mut slot.words);
        state.save(&mut w);
        slot.len = if w.overflowed() { 0 } else { w.len() };
        slot.cycle = self.cycles;
        slot.offer = self.offered;
        self.snapshots += 1;
    }

    /// A setpoint `sp` from publisher `origin` offered at `now_ns`, before the next cycle.
    pub fn offer(&mut self, sp: &Setpoint, origin: u128, now_ns: u64) {
        let n = self.offers.len() as u64;
        self.offers[(self.offered % n) as usize] =
            Offer { setpoint: *sp, origin: [origin as u64, (origin >> 64) as u64], now_ns };
        self.offered += 1;
    }

    /// The loop asked the controller to stop before the next cycle.
    pub fn stop(&mut self) {
        self.stop_pending = true;
    }

    /// The cycle at `now_ns`, `skipped` periods late, with `state` taken, published `reference`.
    pub fn cycle(&mut self, now_ns: u64, skipped: u64, state: Option<&JointState>, reference: &JointReference) {
        let n = self.entries.len() as u64;
        let mut flags = 0;
        if state.is_some() {
            flags |= Entry::HAS_STATE;
        }
        if core::mem::take(&mut self.stop_pending) {
            flags |= Entry::STOP;
        }
        let offers = (self.offered - self.offers_in_entries).min(u64::from(u32::MAX)) as u32;
        self.offers_in_entries = self.offered;
        self.entries[(self.cycles % n) as usize] = Entry {
            now_ns,
            skipped,
            offers,
            flags,
            state: state.copied().unwrap_or_else(JointState::zeroed),
            reference: *reference,
        };
        self.cycles += 1;
    }

    /// The span a file would hold (see the module docs); `None` without a complete one.
    pub fn window(&self) -> Option<Window> {
        let entries_from = self.cycles.saturating_sub(self.entries.len() as u64);
        let offers_from = self.offers_in_entries.saturating_sub(self.offers.len() as u64);
        let kept = self.snapshots.min(SLOTS as u64);
        (self.snapshots - kept..self.snapshots)
            .map(|i| (i as usize % SLOTS, &self.slots[i as usize % SLOTS]))
            .find(|(_, s)| s.len > 0 && s.cycle >= entries_from && s.offer >= offers_from && s.cycle < self.cycles)
            .map(|(slot, s)| Window { cycles: (s.cycle, self.cycles), offers: (s.offer, self.offers_in_entries), slot })
    }

    /// Write the window as a recording file (see the module docs): why (`reason`), the fault
    /// latched (`fault`), the time, and where it came from.
    pub fn write<W: Write>(
        &self,
        out: &mut W,
        shape: (usize, usize),
        reason: u32,
        fault: u32,
        written_ns: u64,
        origin: &Provenance,
    ) -> Result<Window, RecordingError> {
        let window = self.window().ok_or(RecordingError::NoWindow)?;
        let slot = &self.slots[window.slot];
        let header = Header {
            format_version: FORMAT_VERSION,
            layout_version: LAYOUT_VERSION,
            joints: shape.0 as u32,
            task_dim: shape.1 as u32,
            reason,
            fault,
            written_ns,
            entries: window.cycles.1 - window.cycles.0,
            offers: window.offers.1 - window.offers.0,
            snapshot_words: slot.len as u64,
            config_path_len: origin.config_path.len() as u64,
            config_text_len: origin.config_text.len() as u64,
            instance_len: origin.instance.len() as u64,
        };
        out.write_all(&MAGIC)?;
        out.write_all(bytemuck::bytes_of(&header))?;
        for text in [&origin.config_path, &origin.config_text, &origin.instance] {
            out.write_all(text.as_bytes())?;
            out.write_all(&[0; 8][..padding(text.len())])?;
        }
        out.write_all(bytemuck::cast_slice(&slot.words[..slot.len]))?;
        let (n, m) = (self.entries.len() as u64, self.offers.len() as u64);
        for i in window.cycles.0..window.cycles.1 {
            out.write_all(bytemuck::bytes_of(&self.entries[(i % n) as usize]))?;
        }
        for i in window.offers.0..window.offers.1 {
            out.write_all(bytemuck::bytes_of(&self.offers[(i % m) as usize]))?;
        }
        out.flush()?;
        Ok(window)
    }
}

fn padding(len: usize) -> usize {
    (8 - len % 8) % 8
}

/// A recording read back.
#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    /// Its header.
    pub header: Header,
    /// Where it came from.
    pub origin: Provenance,
    /// The controller's state before the first cycle.
    pub snapshot: Vec<u64>,
    /// The cycles, oldest first.
    pub entries: Vec<Entry>,
    /// The setpoints offered, in order.
    pub offers: Vec<Offer>,
}

impl Recording {
    /// Read the recording at `path`.
    pub fn read_file(path: &Path) -> Result<Self, RecordingError> {
        Self::read(&mut io::BufReader::new(std::fs::File::open(path)?))
    }

    /// Read a recording.
    pub fn read<R: Read>(input: &mut R) -> Result<Self, RecordingError> {
        let mut magic = [0u8; 8];
        input.read_exact(&mut magic)?;
        if magic != MAGIC {
            return Err(RecordingError::Format("wrong magic"));
        }
        let header: Header = read_pod(input)?;
        if header.format_version != FORMAT_VERSION {
            return Err(RecordingError::Format("another format version"));
        }
        if header.layout_version != LAYOUT_VERSION {
            return Err(RecordingError::Format("another layout version"));
        }
        let mut text = |len: u64| -> Result<String, RecordingError> {
            let len = usize::try_from(len).map_err(|_| RecordingError::Format("length"))?;
            let whole = len.checked_add(padding(len)).ok_or(RecordingError::Format("length"))?;
            // Read what is there, at most the claimed length: memory grows with the file, never
            // with a corrupt header's claim.
            let mut bytes = Vec::new();
            input.by_ref().take(whole as u64).read_to_end(&mut bytes)?;
            if bytes.len() != whole {
                return Err(RecordingError::Format("truncated: a text is shorter than its header says"));
            }
            bytes.truncate(len);
            String::from_utf8(bytes).map_err(|_| RecordingError::Format("text not UTF-8"))
        };
        let origin = Provenance {
            config_path: text(header.config_path_len)?,
            config_text: text(header.config_text_len)?,
            instance: text(header.instance_len)?,
        };
        Ok(Self {
            snapshot: read_pods(input, header.snapshot_words)?,
            entries: read_pods(input, header.entries)?,
            offers: read_pods(input, header.offers)?,
            header,
            origin,
        })
    }
}

fn read_pod<T: Pod, R: Read>(input: &mut R) -> Result<T, RecordingError> {
    let mut v = T::zeroed();
    input.read_exact(bytemuck::bytes_of_mut(&mut v))?;
    Ok(v)
}

fn read_pods<T: Pod, R: Read>(input: &mut R, count: u64) -> Result<Vec<T>, RecordingError> {
    // Read in bounded chunks: a corrupt count fails at the end of the file, not in `vec!`.
    let count = usize::try_from(count).map_err(|_| RecordingError::Format("count"))?;
    let mut out = Vec::with_capacity(count.min(1 << 10));
    for _ in 0..count {
        out.push(read_pod(input).map_err(|e| match e {
            RecordingError::Io(e) if e.kind() == io::ErrorKind::UnexpectedEof => {
                RecordingError::Format("truncated: the file ends before the records its header counts")
            }
            other => other,
        })?);
    }
    Ok(out)
}

/// Whether two references are the same output: every field bit for bit, but `inputs_ns`,
/// `step_done_ns` and `publish_ns` (stamped by the loop around the cycle, not computed by it).
pub fn same_output(a: &JointReference, b: &JointReference) -> bool {
    let unstamped = |r: &JointReference| JointReference { inputs_ns: 0, step_done_ns: 0, publish_ns: 0, ..*r };
    bytemuck::bytes_of(&unstamped(a)) == bytemuck::bytes_of(&unstamped(b))
}

/// What a replay found.
#[derive(Debug, Clone, PartialEq)]
pub struct Replayed {
    /// The references the replay produced, one per entry.
    pub references: Vec<JointReference>,
    /// Indices of the entries whose reference differed.
    pub mismatches: Vec<usize>,
}

/// Re-run `controller` (built from the recording's configuration, any start) on the recording:
/// restore its snapshot, then per entry stop if the loop did, offer its setpoints, run the
/// cycle; compare every reference with the recorded one ([`same_output`]).
pub fn replay<K, O, const N: usize, const M: usize, const R: usize>(
    controller: &mut Controller<K, O, N, M, R>,
    recording: &Recording,
) -> Result<Replayed, RecordingError>
where
    K: Kinematics<N, M>,
    O: Objective<N, K::Data>,
{
    let recorded = (recording.header.joints as usize, recording.header.task_dim as usize);
    if recorded != (N, M) {
        return Err(RecordingError::Shape { recorded, controller: (N, M) });
    }
    controller.restore(&mut Reader::new(&recording.snapshot)).map_err(RecordingError::Snapshot)?;
    let mut offers = recording.offers.iter();
    let mut out = Replayed { references: Vec::with_capacity(recording.entries.len()), mismatches: Vec::new() };
    for (i, e) in recording.entries.iter().enumerate() {
        if e.flags & Entry::STOP != 0 {
            controller.request_stop();
        }
        for o in offers.by_ref().take(e.offers as usize) {
            controller.offer(&o.setpoint, o.origin(), Instant::from_ns(o.now_ns));
        }
        let state = (e.flags & Entry::HAS_STATE != 0).then_some(&e.state);
        let mut r = JointReference { publish_ns: e.reference.publish_ns, ..JointReference::default() };
        controller.cycle(Instant::from_ns(e.now_ns), e.skipped, None, state, &mut r);
        if !same_output(&r, &e.reference) {
            out.mismatches.push(i);
        }
        out.references.push(r);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rg_config::system::ControllerConfig;
    use rg_config::Scenario;
    use rg_core::planar::Planar;
    use rg_model::{Method, Mode, ScenarioObjective};

    type Fig2 = Controller<Planar<4>, ScenarioObjective<4>, 4, 2, 2>;
    const MS: u64 = 1_000_000;

    fn controller() -> Fig2 {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/paper/fig2.toml");
        let sc = Scenario::load(&path).expect("fig2");
        let c = ControllerConfig { mode: Mode::ClosedLoop, max_task_speed: 50.0, ..Default::default() };
        Controller::new(sc.planar_model::<4>().expect("4 joints"), Method::Rg, c.settings(0.1), None)
    }

    /// Run `cycles` cycles as the runner does (snapshot when due, offers, cycle, record): a
    /// moving stream with a refused replay, a second source, a stall and a plant that lags.
    fn run(c: &mut Fig2, bb: &mut BlackBox, cycles: u64) {
        let p0 = c.kinematics().task(c.q());
        let mut r = JointReference::default();
        for k in 1..=cycles {
            if bb.snapshot_due() {
                bb.snapshot(c);
            }
            let now = k * MS;
            let s = (k as f64 * 0.01).sin();
            let mut offered = Vec::new();
            if k % 2 == 0 {
                offered.push((Setpoint::new(k, now, &[p0[0] - 0.05 * s, p0[1] + 0.02 * s]), 1u128 << 70 | 1));
            }
            if k % 37 == 0 {
                offered.push((Setpoint::new(k - 10, now, &[p0[0], p0[1]]), 1u128 << 70 | 1)); // replayed
                offered.push((Setpoint::new(1, now, &[p0[0], p0[1]]), 2)); // another source
            }
            for (sp, origin) in &offered {
                bb.offer(sp, *origin, now);
                c.offer(sp, *origin, Instant::from_ns(now));
            }
            let mut st = JointState { joint_count: 4, ..JointState::default() };
            st.q[..4].copy_from_slice((c.q() * 0.9999).as_slice());
            let state = (k % 5 != 0).then_some(&st);
            let skipped = u64::from(k % 97 == 0);
            c.cycle(Instant::from_ns(now), skipped, None, state, &mut r);
            r.publish_ns = now + 1000;
            bb.cycle(now, skipped, state, &r);
        }
    }

    fn replay_bytes(bytes: &[u8]) -> Replayed {
        let rec = Recording::read(&mut &bytes[..]).expect("read");
        replay(&mut controller(), &rec).expect("replay")
    }

    #[test]
    fn a_written_window_replays_bit_for_bit() {
        let mut c = controller();
        let mut bb = BlackBox::new(400);
        run(&mut c, &mut bb, 1234);
        let w = bb.window().expect("window");
        assert_eq!(w.cycles, (900, 1234), "the oldest snapshot still whole: segments of 100");
        let origin =
            Provenance { config_path: "/x/fig2.toml".into(), config_text: "a = 1\n".into(), instance: "i".into() };
        let mut bytes = Vec::new();
        bb.write(&mut bytes, (4, 2), reason::REQUEST, 0, 5, &origin).expect("write");
        let rec = Recording::read(&mut &bytes[..]).expect("read");
        assert_eq!((rec.origin.clone(), rec.header.reason, rec.entries.len()), (origin, reason::REQUEST, 334));
        assert_eq!(rec.entries.last().map(|e| e.reference.seq), Some(1234));
        let out = replay_bytes(&bytes);
        assert_eq!(out.mismatches, Vec::<usize>::new());
        assert_eq!(out.references.len(), 334);
        assert!(out.references.iter().any(|r| r.status & rg_ipc::messages::status::SETPOINT_REJECTED != 0));
    }

    #[test]
    fn a_changed_reference_is_found_and_a_foreign_file_refused() {
        let mut c = controller();
        let mut bb = BlackBox::new(400);
        run(&mut c, &mut bb, 500);
        let mut bytes = Vec::new();
        bb.write(&mut bytes, (4, 2), reason::SHUTDOWN, 0, 5, &Provenance::default()).expect("write");
        let mut rec = Recording::read(&mut &bytes[..]).expect("read");
        rec.entries[10].reference.q_ref[2] = f64::from_bits(rec.entries[10].reference.q_ref[2].to_bits() ^ 1);
        let out = replay(&mut controller(), &rec).expect("replay");
        assert_eq!(out.mismatches, vec![10], "one bit off in one reference, and only there");
        bytes[0] ^= 0xff;
        assert!(matches!(Recording::read(&mut &bytes[..]), Err(RecordingError::Format(_))));
    }

    /// A corrupt header's lengths and counts, and a file cut anywhere, are a clear error with
    /// bounded memory, never an abort (a header claiming a 1 TiB config path aborted the replay
    /// in `vec!` before). Seen caught: the old `vec![0u8; len + padding]` reader aborts this
    /// test ("memory allocation of 1099511627776 bytes failed"). The fuzz target
    /// `crates/rg-fuzz` `recording_read` takes any bytes.
    #[test]
    fn a_corrupt_or_truncated_recording_is_an_error_not_an_abort() {
        let mut c = controller();
        let mut bb = BlackBox::new(400);
        run(&mut c, &mut bb, 300);
        let origin =
            Provenance { config_path: "/x/fig2.toml".into(), config_text: "a = 1\n".into(), instance: "i".into() };
        let mut bytes = Vec::new();
        bb.write(&mut bytes, (4, 2), reason::REQUEST, 0, 5, &origin).expect("write");
        let field = |name: &str| {
            let offset = match name {
                "config_path_len" => core::mem::offset_of!(Header, config_path_len),
                "config_text_len" => core::mem::offset_of!(Header, config_text_len),
                "instance_len" => core::mem::offset_of!(Header, instance_len),
                "snapshot_words" => core::mem::offset_of!(Header, snapshot_words),
                "entries" => core::mem::offset_of!(Header, entries),
                _ => core::mem::offset_of!(Header, offers),
            };
            MAGIC.len() + offset
        };
        for name in ["config_path_len", "config_text_len", "instance_len", "snapshot_words", "entries", "offers"] {
            for claim in [1u64 << 40, u64::MAX, u64::MAX / 2] {
                let mut corrupt = bytes.clone();
                let at = field(name);
                corrupt[at..at + 8].copy_from_slice(&claim.to_ne_bytes());
                let read = Recording::read(&mut &corrupt[..]);
                assert!(read.is_err(), "{name} = {claim}: read");
            }
        }
        for cut in [8, 9, 100, bytes.len() / 2, bytes.len() - 1] {
            assert!(Recording::read(&mut &bytes[..cut]).is_err(), "cut at {cut}");
        }
        assert!(Recording::read(&mut &bytes[..]).is_ok());
    }

    #[test]
    fn without_a_whole_segment_there_is_no_window() {
        let mut bb = BlackBox::new(8);
        assert_eq!(bb.window(), None, "nothing recorded");
        let c = controller();
        bb.snapshot(&c);
        let sp = Setpoint::new(1, 0, &[0.0, 0.0]);
        for _ in 0..17 {
            bb.offer(&sp, 1, 0); // more setpoints than the ring holds before one cycle
        }
        bb.cycle(0, 0, None, &JointReference::default());
        assert_eq!(bb.window(), None);
        let mut out = Vec::new();
        assert!(matches!(
            bb.write(&mut out, (4, 2), reason::FAULT, 1, 0, &Provenance::default()),
            Err(RecordingError::NoWindow)
        ));
        bb.clear();
        assert!(bb.snapshot_due());
    }
}
