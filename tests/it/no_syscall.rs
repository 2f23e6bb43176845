//! No system call per controller step: "set every Real input, `fmi2DoStep`, get every Real
//! output" enters the kernel zero times in steady state, for the 2-link controller and the
//! Panda's, every law; so nothing in a step can block, sleep or fault into the kernel on
//! purpose (a page fault is not a system call; prefaulting is the user's part, see
//! `docs/performance.md`). Allocations per step are counted by [`super::zero_alloc`] for the
//! same models and laws.
//!
//! How the calls are counted: a **seccomp filter with user notification**
//! (`SECCOMP_RET_USER_NOTIF`, Linux 5.5 or later). The steps run on a thread of their own,
//! which installs on itself (no `TSYNC`: the filter binds that thread alone, never the test
//! harness's others) a one-instruction filter that hands every system call it makes to a
//! supervisor, the test's own thread, through a listener descriptor. The supervisor records
//! the call's number if the stepping thread is inside a measured section (an atomic flag that
//! thread sets and clears without a system call), then lets the call proceed
//! (`SECCOMP_USER_NOTIF_FLAG_CONTINUE`), so the thread can still free its instance, unwind and
//! exit normally. Chosen over the alternatives because it needs no root and no privilege
//! (`PR_SET_NO_NEW_PRIVS` on that thread suffices), runs in-process on the crate's own C
//! functions (like the allocation counts), counts every call without exception (a
//! `SECCOMP_RET_TRAP` counter must let some calls through uncounted so the thread can exit, and
//! `futex`, the one a contended lock would make, would be among them), and does not depend on
//! `perf_event_paranoid` or tracefs (perf's syscall tracepoints) nor on forking a
//! multi-threaded test process (ptrace). Calls that never enter the kernel (`clock_gettime`
//! through the vDSO) are not system calls and are not counted.
//!
//! The counter is checked against deliberate calls ([`the_counter_sees_a_deliberate_system_call`]):
//! `getpid` counts as exactly one call, and a large allocation as at least one (`mmap`).

use std::ffi::CString;
use std::hint::black_box;
use std::sync::LazyLock;
use std::sync::atomic::{AtomicBool, AtomicI32, Ordering};
use std::time::Duration;

use astsmc_fmu::fmi::model::Causality;
use astsmc_testkit::inst2::{Inst2, OK};
use astsmc_testkit::{Api, Model, Recorder, model, reals, robot_model, vr_of};

/// The listener descriptor is not there yet.
const NOT_YET: i32 = -1;
/// The thread could not install its filter (the errno is logged by that thread's result).
const FAILED: i32 = -2;

/// What the stepping thread shares with the supervisor: the listener, once installed, and
/// whether the thread is inside a measured section.
struct Watch {
    listener: AtomicI32,
    measuring: AtomicBool,
}

/// Handed to the body: [`Meter::count`] measures a section.
struct Meter<'a> {
    watch: &'a Watch,
}

impl Meter<'_> {
    /// Runs `f` with its system calls recorded. The first call installs the filter on the
    /// calling thread (so whatever the body did before, e.g. loading the model, is neither
    /// slowed down nor counted).
    fn count<X>(&self, f: impl FnOnce() -> X) -> X {
        if self.watch.listener.load(Ordering::Acquire) == NOT_YET {
            match install_filter() {
                Ok(fd) => self.watch.listener.store(fd, Ordering::Release),
                Err(e) => {
                    self.watch.listener.store(FAILED, Ordering::Release);
                    panic!("seccomp user notification unavailable: {e}");
                }
            }
        }
        self.watch.measuring.store(true, Ordering::SeqCst);
        let x = f();
        self.watch.measuring.store(false, Ordering::SeqCst);
        x
    }
}

/// Installs, on the calling thread only, a filter that sends every system call to a listener,
/// and returns the listener's descriptor.
fn install_filter() -> std::io::Result<i32> {
    // One instruction: every call, whatever its number or architecture, goes to the listener.
    let mut code = [libc::sock_filter {
        code: (libc::BPF_RET | libc::BPF_K) as u16,
        jt: 0,
        jf: 0,
        k: libc::SECCOMP_RET_USER_NOTIF,
    }];
    let prog = libc::sock_fprog {
        len: code.len() as u16,
        filter: code.as_mut_ptr(),
    };
    // SAFETY: prctl with integer arguments only; no_new_privs binds this thread (and threads
    // it would spawn), which exits at the end of the test.
    if unsafe { libc::prctl(libc::PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0) } != 0 {
        return Err(std::io::Error::last_os_error());
    }
    // SAFETY: `prog` points at `code`, both alive for the call; the kernel copies the program.
    let fd = unsafe {
        libc::syscall(
            libc::SYS_seccomp,
            libc::SECCOMP_SET_MODE_FILTER,
            libc::SECCOMP_FILTER_FLAG_NEW_LISTENER,
            &prog as *const libc::sock_fprog,
        )
    };
    if fd < 0 {
        return Err(std::io::Error::last_os_error());
    }
    Ok(fd as i32)
}

/// Runs `body` on a thread of its own and returns the numbers of the system calls made inside
/// its [`Meter::count`] sections, in order, with the body's result.
fn syscalls_of<R: Send>(body: impl FnOnce(&Meter) -> R + Send) -> (Vec<i64>, R) {
    let watch = Watch {
        listener: AtomicI32::new(NOT_YET),
        measuring: AtomicBool::new(false),
    };
    let mut seen = Vec::new();
    let r = std::thread::scope(|s| {
        let stepping = s.spawn(|| body(&Meter { watch: &watch }));
        supervise(&watch, &mut seen, || stepping.is_finished());
        stepping.join()
    });
    match r {
        Ok(r) => (seen, r),
        Err(panic) => std::panic::resume_unwind(panic),
    }
}

/// Answers the stepping thread's notifications until it has exited, recording the number of
/// each call made while it was measuring.
fn supervise(watch: &Watch, seen: &mut Vec<i64>, finished: impl Fn() -> bool) {
    let fd = loop {
        match watch.listener.load(Ordering::Acquire) {
            NOT_YET if finished() => return,
            NOT_YET => std::thread::sleep(Duration::from_millis(1)),
            FAILED => return,
            fd => break fd,
        }
    };
    loop {
        let mut p = libc::pollfd {
            fd,
            events: libc::POLLIN,
            revents: 0,
        };
        // SAFETY: one valid pollfd.
        let n = unsafe { libc::poll(&mut p, 1, 50) };
        if n == 0 {
            if finished() {
                break;
            }
            continue;
        }
        if n < 0 || p.revents & libc::POLLIN == 0 {
            // POLLHUP: the filter has no thread left.
            break;
        }
        // SAFETY: the kernel requires a zeroed struct; both are plain data.
        let mut req: libc::seccomp_notif = unsafe { std::mem::zeroed() };
        // SAFETY: `req` is a seccomp_notif the kernel writes into.
        if unsafe { libc::ioctl(fd, libc::SECCOMP_IOCTL_NOTIF_RECV, &mut req) } != 0 {
            // ENOENT: the call was interrupted before we got it; nothing to answer.
            continue;
        }
        if watch.measuring.load(Ordering::SeqCst) {
            seen.push(i64::from(req.data.nr));
        }
        let mut resp = libc::seccomp_notif_resp {
            id: req.id,
            val: 0,
            error: 0,
            flags: libc::SECCOMP_USER_NOTIF_FLAG_CONTINUE as u32,
        };
        // SAFETY: `resp` answers the notification just received; ENOENT (the thread was
        // interrupted meanwhile) is harmless.
        unsafe { libc::ioctl(fd, libc::SECCOMP_IOCTL_NOTIF_SEND, &mut resp) };
    }
    // SAFETY: the listener is ours and no longer used.
    unsafe { libc::close(fd) };
}

#[test]
fn the_counter_sees_a_deliberate_system_call() {
    // Without this the zero counts below would prove nothing.
    let (seen, pid) = syscalls_of(|m| {
        // SAFETY: getpid takes no argument.
        m.count(|| unsafe { libc::syscall(libc::SYS_getpid) })
    });
    assert_eq!(pid, i64::from(std::process::id()));
    assert_eq!(seen, vec![libc::SYS_getpid], "getpid, once");
    // Nothing measured, nothing recorded, whatever the thread does outside.
    let (seen, _) = syscalls_of(|m| {
        // SAFETY: as above.
        let _ = unsafe { libc::syscall(libc::SYS_getpid) };
        m.count(|| black_box(1.0f64).sqrt())
    });
    assert_eq!(seen, Vec::<i64>::new());
    // 64 MiB is far past malloc's mmap threshold: the allocation maps and the free unmaps.
    let (seen, _) = syscalls_of(|m| m.count(|| drop(black_box(vec![1u8; 64 << 20]))));
    assert!(
        seen.contains(&libc::SYS_mmap) && seen.contains(&libc::SYS_munmap),
        "a large allocation: {seen:?}"
    );
}

// ----- controller steps through the C functions ------------------------------------------

const H: f64 = 1e-3;
const WARMUP: usize = 200;
const MEASURED: usize = 2000;

/// The crate's own FMI 2 functions, called in-process through the kit's driver.
static API: LazyLock<Api> = LazyLock::new(Api::in_process);

/// An initialized instance of `m` (logging off) whose resources are the folder `resources`,
/// with `ints` set before initialization.
fn initialized(m: &impl Model, resources: &str, ints: &[(&str, i32)]) -> Inst2<'static> {
    let uri = format!("file://{resources}");
    let name = CString::new(format!("{}-no-syscall", m.identifier())).unwrap();
    let mut inst = Inst2::with(
        &API,
        &m.guid(),
        name.to_str().unwrap(),
        &uri,
        false,
        Recorder::default(),
    )
    .unwrap_or_else(|_| panic!("{}: fmi2Instantiate failed", m.identifier()));
    assert_eq!(inst.setup(None), OK);
    for &(n, v) in ints {
        assert_eq!(inst.set_integer(&[vr_of(m, n)], &[v]), OK, "{n} = {v}");
    }
    assert_eq!(inst.enter(), OK);
    assert_eq!(inst.exit(), OK, "{}: exit initialization", m.identifier());
    inst
}

/// The inputs q, dq, q_ref, dq_ref, ddq_ref of `n` joints near a tracking run, changing every
/// step, with errors that cross zero (both branches of the surfaces and adaptive laws).
fn input(n: usize, i: usize, t: f64) -> f64 {
    let j = (i % n) as f64;
    match i / n {
        0 => 0.5 * (0.2 * t).cos() + 0.05 * (7.0 * t + j).sin(),
        1 => -0.1 * (0.2 * t).sin() + 0.3 * (5.0 * t + j).cos(),
        2 => 0.5 * (0.2 * t).cos(),
        3 => -0.1 * (0.2 * t).sin(),
        _ => -0.02 * (0.2 * t).cos(),
    }
}

/// The system calls of `MEASURED` steady-state controller steps (after `WARMUP`), each "set
/// every Real input, fmi2DoStep, get every Real output", of the controller `m` with law `law`.
fn syscalls_per_step(m: &(impl Model + Sync), resources: &str, n: usize, law: i32) -> Vec<i64> {
    let (seen, ()) = syscalls_of(|meter| {
        let mut inst = initialized(m, resources, &[("controller", law)]);
        let ins = reals(m, Causality::Input);
        let outs = reals(m, Causality::Output);
        assert_eq!(ins.len(), 5 * n, "q, dq, q_ref, dq_ref, ddq_ref");
        let mut u = vec![0.0; ins.len()];
        let mut y = vec![0.0; outs.len()];
        let mut step = |k: usize| {
            let t = k as f64 * H;
            for (i, x) in u.iter_mut().enumerate() {
                *x = input(n, i, t);
            }
            let s = (
                inst.set_real(&ins, &u),
                inst.step_at(t, H),
                inst.get_real_into(&outs, &mut y),
            );
            assert_eq!(s, (OK, OK, OK), "{} law {law}, step {k}", m.identifier());
        };
        for k in 0..WARMUP {
            step(k);
        }
        meter.count(|| {
            for k in WARMUP..WARMUP + MEASURED {
                step(k);
            }
        });
        assert!(y.iter().all(|x| x.is_finite()), "{y:?}");
    });
    seen
}

fn assert_none(what: &str, seen: Vec<i64>) {
    assert_eq!(
        seen,
        Vec::<i64>::new(),
        "{what}: system call numbers over {MEASURED} steady-state steps"
    );
    println!("{what}: 0 system calls in {MEASURED} x (fmi2SetReal, fmi2DoStep, fmi2GetReal)");
}

#[test]
fn a_two_link_controller_step_makes_no_system_call_for_every_law() {
    let m = model("SlidingModeController");
    for law in 1..=5 {
        let seen = syscalls_per_step(m, "/nonexistent", 2, law);
        assert_none(&format!("2-link SlidingModeController law {law}"), seen);
    }
}

#[test]
fn a_panda_controller_step_makes_no_system_call_for_every_law() {
    let (m, dir) = robot_model("panda", "robot-controller", "SlidingModeController");
    let dir = dir.path().display().to_string();
    for law in 1..=5 {
        let seen = syscalls_per_step(&m, &dir, 7, law);
        assert_none(&format!("Panda SlidingModeController law {law}"), seen);
    }
}
