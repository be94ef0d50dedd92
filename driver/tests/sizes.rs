//! The memory figures the docs state (x86-64; the Cortex-M4F is no larger).

use core::mem::size_of;
use urplan_driver::{FrameDecoder, Receiver, Sender};

#[test]
fn state_machines_take_what_the_readme_says() {
    assert!(
        size_of::<Receiver<32>>() <= 2664,
        "{}",
        size_of::<Receiver<32>>()
    );
    assert!(
        size_of::<Sender<32>>() <= 2392,
        "{}",
        size_of::<Sender<32>>()
    );
    // Per slot: 36 bytes in the box's buffer, 48 in the sender's window.
    assert_eq!(
        size_of::<Receiver<64>>() - size_of::<Receiver<32>>(),
        32 * 36
    );
    assert_eq!(size_of::<Sender<64>>() - size_of::<Sender<32>>(), 32 * 48);
    assert!(size_of::<FrameDecoder>() <= 128);
}
