//! `urplan_model`'s URDF reader and chain check must never panic, whatever
//! text they get: a parse error, a refused chain or a model, nothing else.
#![no_main]

use libfuzzer_sys::fuzz_target;
use urplan_model::chain::Chain;
use urplan_model::urdf::Urdf;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(u) = Urdf::parse(text) {
        let tip = u.links.last().map(|l| l.name.clone()).unwrap_or_default();
        for limit in [None, Some(std::f64::consts::TAU)] {
            if let Ok(c) = Chain::new(&u, &tip, limit) {
                let _ = c.check_fk(&u, 4, 1e-6, 1e-6);
                let _ = c.core_fk_deviation(&u, 4);
            }
        }
    }
});
