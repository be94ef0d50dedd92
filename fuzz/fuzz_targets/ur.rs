//! `driver::ur`'s decoders must never panic, whatever bytes they get: the
//! reverse-interface decoder, RTDE packets from either side, data packages
//! through a recipe, and the framer fed the input in chunks.
#![no_main]

use libfuzzer_sys::fuzz_target;
use urplan_driver::ur::rtde::{Field, FieldType, Origin, Packet, Recipe, RobotState, types_csv};
use urplan_driver::ur::{ReverseMsg, RtdeFramer};

fuzz_target!(|data: &[u8]| {
    if let Ok(m) = ReverseMsg::decode(data) {
        assert_eq!(ReverseMsg::decode(&m.encode()), Ok(m));
    }
    let mut t = [0u8; 256];
    let types = types_csv(&Field::STATE.map(|f| Some(f.ty())), &mut t).unwrap_or("");
    let recipe = Recipe::from_reply(1, types, &Field::STATE).ok();
    let mut state = RobotState::default();
    for from in [Origin::Client, Origin::Robot] {
        if let Ok(Packet::DataPackage { recipe: id, data }) = Packet::decode(data, from)
            && let Some(r) = &recipe
        {
            let _ = state.update(r, id, data);
        }
        if let Ok(Packet::SetupOutputsReply { recipe, types }) = Packet::decode(data, from) {
            let _ = Recipe::from_reply(recipe, types, &Field::STATE);
            let _ = types.split(',').map(FieldType::from_name).count();
        }
    }
    // The same bytes as a stream, cut into chunks whose sizes the input picks.
    let mut f = RtdeFramer::<512>::new();
    let mut rest = data;
    let mut out = [0u8; 512];
    while let Some((&n, tail)) = rest.split_first() {
        let (chunk, tail) = tail.split_at(usize::from(n % 64).min(tail.len()));
        rest = tail;
        let mut chunk = chunk;
        while !chunk.is_empty() {
            let took = f.push(chunk);
            chunk = &chunk[took..];
            loop {
                match f.ready() {
                    Ok(Some(size)) => {
                        if let Ok(p) = Packet::decode(&f.packet()[..size], Origin::Robot) {
                            // What decodes re-encodes to a packet that decodes the same.
                            if let Ok(n) = p.encode(&mut out) {
                                assert_eq!(Packet::decode(&out[..n], Origin::Robot), Ok(p));
                            }
                        }
                        f.consume(size);
                    }
                    Ok(None) => break,
                    Err(_) => break,
                }
            }
            if took == 0 && f.ready().ok().flatten().is_none() {
                break;
            }
        }
    }
});
