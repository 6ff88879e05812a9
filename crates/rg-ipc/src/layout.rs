//! Every message's layout as data: its iceoryx2 type name, size and each field's offset and size,
//! in declaration order. The foreign-language peers are checked against this one table
//! (`tests/c_header.rs` for `include/rg_ipc.h`, the root `tests/python_peer.rs` for the Python
//! package), so a field added in Rust and forgotten there fails a test.
use core::mem::{offset_of, size_of};

use iceoryx2::prelude::ZeroCopySend;

use crate::{ControllerTelemetry, JointReference, JointState, Setpoint};

/// One field.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Field {
    /// Its name in Rust (and in the C header and the Python package).
    pub name: &'static str,
    /// Byte offset.
    pub offset: usize,
    /// Byte size.
    pub size: usize,
}

/// One message.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Message {
    /// The Rust type's name (`Setpoint`, …).
    pub name: &'static str,
    /// The iceoryx2 type name peers must use (`rg::Setpoint`, …).
    pub type_name: &'static str,
    /// Byte size.
    pub size: usize,
    /// Every field, in declaration order.
    pub fields: Vec<Field>,
}

/// The size of the field `f` selects.
fn field_size<T, F>(_f: fn(&T) -> &F) -> usize {
    size_of::<F>()
}

fn type_name<T: ZeroCopySend>() -> &'static str {
    // SAFETY: reading the name the derive gave the type; nothing is sent.
    unsafe { T::type_name() }
}

macro_rules! message {
    ($t:ident, [$($f:ident),* $(,)?]) => {
        Message {
            name: stringify!($t),
            type_name: type_name::<$t>(),
            size: size_of::<$t>(),
            fields: vec![$(Field { name: stringify!($f), offset: offset_of!($t, $f), size: field_size(|m: &$t| &m.$f) }),*],
        }
    };
}

/// The four messages.
pub fn messages() -> [Message; 4] {
    [
        message!(
            Setpoint,
            [layout_version, task_dim, seq, stamp_ns, flags, source_id, target, feed_forward, _reserved2]
        ),
        message!(
            JointReference,
            [
                layout_version,
                joint_count,
                seq,
                setpoint_seq,
                setpoint_stamp_ns,
                cycle_start_ns,
                publish_ns,
                status,
                basis_mask,
                objective,
                task_error,
                q_ref,
                setpoint_check,
                fault,
                orientation_error,
                step_done_ns,
                inputs_ns,
            ]
        ),
        message!(
            JointState,
            [layout_version, joint_count, seq, stamp_ns, reference_seq, q, status, _reserved, reference_received_ns]
        ),
        message!(
            ControllerTelemetry,
            [
                layout_version,
                status,
                cycle,
                cycle_start_ns,
                wakeup_lateness_ns,
                compute_ns,
                overruns,
                allocations,
                setpoint_age_ns,
                guard_trips,
                connection_allocations,
                longest_skip,
                setpoint_check,
                fault,
                refused_setpoints,
                other_source_setpoints,
                pose_reference,
                pose_measured,
                pose_measured_ns,
                task_dim,
                _reserved,
                phase_ns,
                _reserved2,
            ]
        ),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The fields tile each message: no gap, no overlap, nothing after the last (every gap is an
    /// explicit `_reserved` field, as the contract says).
    #[test]
    fn the_fields_tile_each_message() {
        for m in messages() {
            let mut end = 0;
            for f in &m.fields {
                assert_eq!(f.offset, end, "{}.{} after a gap or overlap", m.name, f.name);
                end = f.offset + f.size;
            }
            assert_eq!(end, m.size, "{}: bytes after the last field", m.name);
            assert_eq!(m.type_name, format!("rg::{}", m.name));
        }
    }
}
