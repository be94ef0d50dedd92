//! `urplan_model`'s STL reader (stl_io behind it) must never panic: binary
//! or ASCII, truncated or not, it returns triangles or one error.
#![no_main]

use libfuzzer_sys::fuzz_target;
use urplan_model::mesh::parse_stl;

fuzz_target!(|data: &[u8]| {
    if let Ok(t) = parse_stl(data) {
        assert!(!t.is_empty());
        assert!(t.iter().flatten().all(|p| p.coords.iter().all(|x| x.is_finite())));
    }
});
