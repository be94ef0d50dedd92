//! The memory figures the docs state (x86-64; the Cortex-M4F is no larger).

use core::mem::size_of;
use urplan_driver::{FrameDecoder, Receiver, Sender};

#[test]
fn state_machines_take_what_the_readme_says() {
    assert!(
        size_of::<Receiver<32>>() <= 3704,
        "{}",
        size_of::<Receiver<32>>()
    );
    assert!(
        size_of::<Sender<32>>() <= 2400,
        "{}",
        size_of::<Sender<32>>()
    );
    // Per slot: 68 bytes in the box (36 buffer, 32 reorder store), 48 in the sender.
    assert_eq!(
        size_of::<Receiver<64>>() - size_of::<Receiver<32>>(),
        32 * 68
    );
    assert_eq!(size_of::<Sender<64>>() - size_of::<Sender<32>>(), 32 * 48);
    assert!(size_of::<FrameDecoder>() <= 128);
}
