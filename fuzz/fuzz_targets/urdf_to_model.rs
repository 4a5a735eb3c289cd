//! URDF text → Model must never panic: every input is a Model or a typed error.
#![no_main]

use libfuzzer_sys::fuzz_target;
use saffron_multibody::{load_urdf_str, Data, LoadOptions, Root};
use std::path::Path;

fuzz_target!(|bytes: &[u8]| {
    // Panics inside urdf-rs's XML layer are caught by the loader and reported as parse errors;
    // every other panic is a crash.
    static HOOK: std::sync::Once = std::sync::Once::new();
    HOOK.call_once(|| {
        std::panic::set_hook(Box::new(|info| {
            if !saffron_multibody::urdf::is_parsing_urdf() {
                eprintln!("{info}");
                std::process::abort();
            }
        }))
    });
    let Ok(text) = std::str::from_utf8(bytes) else { return };
    for root in [Root::Fixed, Root::FreeFlyer] {
        if let Ok(model) = load_urdf_str(text, Path::new("fuzz.urdf"), LoadOptions::new(root)) {
            // A loaded model must also be usable at its neutral configuration.
            let mut data = Data::new(&model);
            let q = model.neutral();
            saffron_multibody::crba(&model, &mut data, q.as_slice());
            saffron_multibody::center_of_mass(&model, &mut data, q.as_slice());
        }
    }
});
