//! Tail latency of the Panda controller step, as a 1 kHz loop on a real arm would run it:
//! `fmi2SetReal` of the 35 inputs (q, dq, q_ref, dq_ref, ddq_ref), `fmi2DoStep`, `fmi2GetReal`
//! of the 7 torques, through the C API of `dist/Panda/SlidingModeController.fmu` (the FMU
//! `./build-fmu.sh` builds, loaded with the `fmi` crate), 10^6 consecutive steps on one thread,
//! each timed on its own. Prints p50, p99, p99.9, p99.99 and the maximum (ns), the clock's own
//! floor (two reads back to back, same percentiles), and the machine's conditions (CPU model,
//! frequency governor if readable, clock source, kernel preemption model, load average, and
//! the CPU time the rest of the machine used during the run). Goal (issue 26): p99.99 at most
//! 3 × p50; the last line says whether it is met.
//!
//! Timing: the wall clock (`Instant`, `CLOCK_MONOTONIC` through the vDSO, no system call), not
//! the thread's CPU clock: a control loop misses its deadline on wall time, preemption
//! included, and the thread CPU clock is itself a system call. The inputs change every step
//! (a tracking run's shape, errors crossing zero, computed outside the timed region), so the
//! laws' branches are taken as in a run. Before the measured steps, `mlockall` is tried
//! (locked memory: no page fault can stall a step) and 10^4 warm-up steps run.
//!
//!     ./build-fmu.sh && cargo bench --bench controller_latency
//!     cargo bench --bench controller_latency -- --law 3     # another law (1..5, default 1)
//!     cargo bench --bench controller_latency -- --steps 100000
//!     cargo bench --bench controller_latency -- --pin 1     # pin the thread to CPU 1

use std::hint::black_box;
use std::time::Instant;

use astsmc_testkit::dist::import_path;
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common};
use fmi::traits::FmiImport;

const H: f64 = 1e-3;
const N: usize = 7;
const WARMUP: usize = 10_000;

struct Options {
    steps: usize,
    law: i32,
    pin: Option<usize>,
}

fn options() -> Options {
    let mut o = Options {
        steps: 1_000_000,
        law: 1,
        pin: None,
    };
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = |what: &str| -> usize {
            args.next()
                .and_then(|v| v.parse().ok())
                .unwrap_or_else(|| panic!("{what} N"))
        };
        match a.as_str() {
            "--steps" => o.steps = value("--steps"),
            "--law" => o.law = value("--law") as i32,
            "--pin" => o.pin = Some(value("--pin")),
            // `cargo bench` passes --bench.
            _ => {}
        }
    }
    o
}

fn vr(imp: &Fmi2Import, name: &str) -> u32 {
    imp.model_description()
        .model_variables
        .variables
        .iter()
        .find(|v| v.name == name)
        .unwrap_or_else(|| panic!("no variable {name}"))
        .value_reference
}

/// Input `i` of the 5N at time `t`: a tracking run's shape, errors crossing zero.
fn input(i: usize, t: f64) -> f64 {
    let j = (i % N) as f64;
    match i / N {
        0 => 0.5 * (0.2 * t).cos() + 0.05 * (7.0 * t + j).sin(),
        1 => -0.1 * (0.2 * t).sin() + 0.3 * (5.0 * t + j).cos(),
        2 => 0.5 * (0.2 * t).cos(),
        3 => -0.1 * (0.2 * t).sin(),
        _ => -0.02 * (0.2 * t).cos(),
    }
}

/// The sorted sample's quantile `p` (nearest rank).
fn pct(sorted: &[u32], p: f64) -> u32 {
    let k = ((p * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len());
    sorted[k - 1]
}

fn read(path: &str) -> Option<String> {
    std::fs::read_to_string(path)
        .ok()
        .map(|s| s.trim().to_string())
}

/// Busy and total jiffies of the whole machine (`/proc/stat`, first line).
fn machine_jiffies() -> (u64, u64) {
    let stat = read("/proc/stat").unwrap_or_default();
    let v: Vec<u64> = stat
        .lines()
        .next()
        .unwrap_or("")
        .split_whitespace()
        .skip(1)
        .filter_map(|x| x.parse().ok())
        .collect();
    let total: u64 = v.iter().sum();
    // idle and iowait are the 4th and 5th fields.
    let idle = v.get(3).copied().unwrap_or(0) + v.get(4).copied().unwrap_or(0);
    (total - idle, total)
}

/// This process's CPU time (user + system), jiffies (`/proc/self/stat`, fields 14 and 15).
fn own_jiffies() -> u64 {
    let s = read("/proc/self/stat").unwrap_or_default();
    let after = s.rsplit_once(')').map(|x| x.1).unwrap_or("");
    let f: Vec<u64> = after
        .split_whitespace()
        .filter_map(|x| x.parse().ok())
        .collect();
    // After the name: state (not a number, skipped by the parse), then fields 4.. as numbers;
    // utime and stime are fields 14 and 15, i.e. the 11th and 12th numbers here.
    f.get(10).copied().unwrap_or(0) + f.get(11).copied().unwrap_or(0)
}

fn print_row(what: &str, sorted: &[u32]) {
    println!(
        "{what:<28} {:>8} {:>8} {:>8} {:>8} {:>9}",
        pct(sorted, 0.5),
        pct(sorted, 0.99),
        pct(sorted, 0.999),
        pct(sorted, 0.9999),
        sorted[sorted.len() - 1]
    );
}

fn main() {
    let o = options();
    let path = astsmc_testkit::dist_dir().join("Panda/SlidingModeController.fmu");
    assert!(
        path.exists(),
        "{} is missing: run ./build-fmu.sh",
        path.display()
    );
    let imp = import_path(&path);
    let mut inst = imp
        .instantiate_cs("latency", false, false)
        .unwrap_or_else(|e| {
            panic!(
                "{}: {e:?}; a stale dist/? run ./build-fmu.sh",
                path.display()
            )
        });
    inst.setup_experiment(None, 0.0, None).expect("setup");
    inst.set_integer(&[vr(&imp, "controller")], &[o.law])
        .expect("law");
    inst.enter_initialization_mode().expect("enter");
    inst.exit_initialization_mode().expect("exit");
    let ins: Vec<u32> = ["q", "dq", "q_ref", "dq_ref", "ddq_ref"]
        .iter()
        .flat_map(|s| {
            (1..=N)
                .map(|i| vr(&imp, &format!("{s}[{i}]")))
                .collect::<Vec<_>>()
        })
        .collect();
    let outs: Vec<u32> = (1..=N).map(|i| vr(&imp, &format!("tau[{i}]"))).collect();

    if let Some(cpu) = o.pin {
        // SAFETY: a zeroed cpu_set_t is an empty set; CPU_SET writes within it; the call
        // reads it for the calling thread (pid 0).
        let ok = unsafe {
            let mut set: libc::cpu_set_t = std::mem::zeroed();
            libc::CPU_SET(cpu, &mut set);
            libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) == 0
        };
        println!("pinned to CPU {cpu}: {ok}");
    }
    let mut times = vec![0u32; o.steps];
    let mut floor = vec![0u32; o.steps];
    // SAFETY: flags only; failure (no privilege, RLIMIT_MEMLOCK) is reported, not fatal.
    let locked = unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) } == 0;

    let mut u = vec![0.0; ins.len()];
    let mut tau = vec![0.0; N];
    let mut step = |k: usize, u: &mut [f64], tau: &mut [f64]| -> u32 {
        let t = k as f64 * H;
        for (i, x) in u.iter_mut().enumerate() {
            *x = input(i, t);
        }
        let t0 = Instant::now();
        inst.set_real(&ins, u).expect("fmi2SetReal");
        inst.do_step(t, H, true).expect("fmi2DoStep");
        inst.get_real(&outs, tau).expect("fmi2GetReal");
        let dt = t0.elapsed();
        black_box(&tau);
        dt.as_nanos().min(u32::MAX as u128) as u32
    };
    for k in 0..WARMUP {
        step(k, &mut u, &mut tau);
    }
    let load_before = read("/proc/loadavg").unwrap_or_default();
    let (busy0, total0) = machine_jiffies();
    let own0 = own_jiffies();
    let wall = Instant::now();
    for (k, slot) in times.iter_mut().enumerate() {
        *slot = step(WARMUP + k, &mut u, &mut tau);
    }
    let wall = wall.elapsed().as_secs_f64();
    let (busy1, total1) = machine_jiffies();
    let own1 = own_jiffies();
    let load_after = read("/proc/loadavg").unwrap_or_default();
    assert!(tau.iter().all(|x| x.is_finite()), "{tau:?}");
    for slot in floor.iter_mut() {
        let t0 = Instant::now();
        *slot = t0.elapsed().as_nanos() as u32;
    }

    // Machine conditions.
    let cpu = read("/proc/cpuinfo")
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string())
        })
        .unwrap_or_else(|| "unknown".into());
    // SAFETY: sysconf takes an integer name and returns a count (not the affinity mask, which
    // --pin narrowed).
    let cpus = unsafe { libc::sysconf(libc::_SC_NPROCESSORS_ONLN) }.max(1) as usize;
    let governor = read("/sys/devices/system/cpu/cpu0/cpufreq/scaling_governor")
        .unwrap_or_else(|| "not readable (no cpufreq: a VM?)".into());
    let clock = read("/sys/devices/system/clocksource/clocksource0/current_clocksource")
        .unwrap_or_else(|| "unknown".into());
    let kernel = read("/proc/sys/kernel/osrelease").unwrap_or_default();
    let version = read("/proc/sys/kernel/version").unwrap_or_default();
    let preempt = ["PREEMPT_RT", "PREEMPT_DYNAMIC", "PREEMPT"]
        .into_iter()
        .find(|p| version.contains(p))
        .unwrap_or("none (voluntary)");
    // Jiffies of the whole machine minus ours, as cores busy on average over the run.
    let ticks = (total1 - total0).max(1) as f64 / cpus.max(1) as f64;
    let others = (busy1 - busy0).saturating_sub(own1 - own0) as f64 / ticks;
    println!("Panda controller step (law {}) through the C API", o.law);
    println!("  {}", path.display());
    println!(
        "  {} steps after {WARMUP} warm-up, {:.2} s wall",
        o.steps, wall
    );
    println!("machine: {cpu}, {cpus} CPUs, governor: {governor}, clock source: {clock}");
    println!("kernel {kernel} ({preempt}); memory locked (mlockall): {locked}");
    println!("load average before: {load_before}");
    println!("load average after:  {load_after}");
    println!("other work during the run: {others:.2} cores busy on average (of {cpus})");
    println!();
    println!(
        "{:<28} {:>8} {:>8} {:>8} {:>8} {:>9}",
        "ns", "p50", "p99", "p99.9", "p99.99", "max"
    );
    times.sort_unstable();
    floor.sort_unstable();
    print_row("set + fmi2DoStep + get", &times);
    print_row("clock floor (empty)", &floor);
    let (p50, p9999) = (pct(&times, 0.5), pct(&times, 0.9999));
    let ratio = p9999 as f64 / p50 as f64;
    let above = times.iter().filter(|&&t| t > 3 * p50).count();
    println!();
    println!(
        "steps over 3 x p50: {above} of {} ({:.4} %)",
        times.len(),
        100.0 * above as f64 / times.len() as f64
    );
    println!(
        "p99.99 / p50 = {ratio:.2} (goal at most 3): {}",
        if ratio <= 3.0 { "met" } else { "not met" }
    );
}
