//! Random text into the robot-description parsers (URDF and DH), and every accepted
//! description through the dynamics at one state. The first byte picks the parser and, for a
//! URDF, the chain options: bit 1 a `--tip`, bit 2 a `--base` (the first and the last
//! `name="..."` of the text, so that they often name links), bit 3 `--branches drop`; the
//! rest is the text (lossy UTF-8). Findings: a crash, a sanitizer report, a panic, a leak or a
//! timeout; a rejected description is the expected outcome for most inputs.
//!
//! One panic is known and contained: the XML library under urdf-rs panics on some malformed
//! namespaces, and `from_urdf_str` turns it into a syntax error (tests/it/robot_descriptions.rs).
//! libfuzzer-sys aborts on every panic, caught or not, so this target lets that one through
//! (by where it is raised) and still aborts on any other.
#![no_main]

use std::sync::Once;

use astsmc_fmu::dynamics::Manipulator;
use astsmc_fmu::dynamics::rigid_body::{Chain, Workspace};
use astsmc_fmu::robots::{
    Branches, RobotDescription, UrdfOptions, from_dh_str, from_urdf_str, from_urdf_str_with,
    to_urdf_string,
};
use libfuzzer_sys::fuzz_target;
use nalgebra::SVector;

fn exercise<const N: usize>(d: &RobotDescription) {
    let Ok(chain) = d.chain::<N>() else {
        panic!("a description of {} joints did not build Chain<{N}>", d.dof());
    };
    let chain: Chain<N> = chain;
    let q = SVector::<f64, N>::from_element(0.5);
    let mut ws = Workspace::<N>::default();
    let t = chain.terms(&q, &q);
    std::hint::black_box(t);
    std::hint::black_box(chain.rnea(&mut ws, &q, &q, &q));
    std::hint::black_box(chain.forward_dynamics(&mut ws, &q, &q, &q));
}

fn let_the_known_xml_panic_through() {
    static HOOK: Once = Once::new();
    HOOK.call_once(|| {
        let libfuzzer_hook = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if info.location().is_some_and(|l| l.file().contains("/RustyXML-")) {
                return;
            }
            libfuzzer_hook(info)
        }));
    });
}

fuzz_target!(|data: &[u8]| {
    let_the_known_xml_panic_through();
    let Some((&which, rest)) = data.split_first() else {
        return;
    };
    let text = String::from_utf8_lossy(rest);
    let parsed = if which % 2 == 0 {
        let names: Vec<&str> = text
            .split("name=\"")
            .skip(1)
            .filter_map(|s| s.split('"').next())
            .collect();
        let options = UrdfOptions {
            tip: (which & 2 != 0).then(|| names.last().unwrap_or(&"tip").to_string()),
            base: (which & 4 != 0).then(|| names.first().unwrap_or(&"base").to_string()),
            branches: if which & 8 != 0 {
                Branches::Drop
            } else {
                Branches::Merge
            },
        };
        from_urdf_str_with(&text, &options)
    } else {
        from_dh_str(&text)
    };
    let Ok(d) = parsed else {
        return;
    };
    // What is written back as URDF reads back.
    let _ = from_urdf_str(&to_urdf_string(&d));
    match d.dof() {
        1 => exercise::<1>(&d),
        2 => exercise::<2>(&d),
        3 => exercise::<3>(&d),
        4 => exercise::<4>(&d),
        5 => exercise::<5>(&d),
        6 => exercise::<6>(&d),
        7 => exercise::<7>(&d),
        8 => exercise::<8>(&d),
        _ => {}
    }
});
