//! A driver for instruction counts (valgrind --tool=callgrind), not a timing: calls one
//! rigid-body algorithm K times at a fixed state and exits, so that the difference of the
//! counts at two K over the difference of the K is the cost of one call.
//! benches/pinocchio/crba_instructions.sh runs it beside Pinocchio's
//! (benches/pinocchio/crba_instructions.cpp), with the same state: the LCG of
//! benches/pinocchio/rigid_body_timing.cpp.
//!
//!     crba_instructions ROBOT ALGORITHM K     (ROBOT: panda puma560 ur5;
//!                                              ALGORITHM: rnea crba aba mass_and_bias)

use std::hint::black_box;

use astsmc_fmu::dynamics::Manipulator;
use astsmc_fmu::dynamics::rigid_body::{Chain, Workspace};
use astsmc_fmu::robots::Builtin;
use nalgebra::SVector;

fn run<const N: usize>(b: Builtin, alg: &str, k: usize) -> f64 {
    let chain: Chain<N> = b.description().unwrap().chain().unwrap();
    // The LCG of rigid_body_timing.cpp, in its order (q, v, a, tau per joint).
    let mut s: u32 = 7;
    let mut rnd = || {
        s = s.wrapping_mul(1103515245).wrapping_add(12345);
        4.0 * f64::from((s >> 8) & 0xffff) / 65535.0 - 2.0
    };
    let (mut q, mut dq, mut ddq, mut tau) = (
        SVector::<f64, N>::zeros(),
        SVector::<f64, N>::zeros(),
        SVector::<f64, N>::zeros(),
        SVector::<f64, N>::zeros(),
    );
    for i in 0..N {
        q[i] = rnd();
        dq[i] = rnd();
        ddq[i] = rnd();
        tau[i] = rnd();
    }
    let mut ws = Workspace::<N>::default();
    let mut sink = 0.0;
    for _ in 0..k {
        sink += match alg {
            "rnea" => chain.rnea(&mut ws, black_box(&q), black_box(&dq), black_box(&ddq))[0],
            "crba" => chain.crba(&mut ws, black_box(&q))[(0, 0)],
            "aba" => chain
                .aba(&mut ws, black_box(&q), black_box(&dq), black_box(&tau))
                .unwrap()[0],
            "mass_and_bias" => {
                let (m, bias) = chain.mass_and_bias(black_box(&q), black_box(&dq));
                m[(0, 0)] + bias[0]
            }
            _ => panic!("unknown algorithm {alg}"),
        };
        sink = black_box(sink);
    }
    sink
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    // `cargo bench` runs every bench target with `--bench`: nothing to do then.
    if args.len() != 4 {
        eprintln!("usage: {} ROBOT ALGORITHM K", args[0]);
        return;
    }
    let k: usize = args[3].parse().expect("K");
    let sink = match args[1].as_str() {
        "panda" => run::<7>(Builtin::Panda, &args[2], k),
        "puma560" => run::<6>(Builtin::Puma560, &args[2], k),
        "ur5" => run::<6>(Builtin::Ur5, &args[2], k),
        r => panic!("unknown robot {r}"),
    };
    println!("{sink}");
}
