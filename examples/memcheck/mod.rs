//! What the two valgrind drivers (`valgrind_driver`, FMI 2, and `valgrind_driver3`, FMI 3)
//! share: the command line, the status checks and the FMU-state calls, which both faces
//! declare alike but for the byte type of the serialized state (and, since both headers give
//! the same values to their statuses, the same checks serve both).

use std::ffi::{CString, c_uint, c_void};
use std::ptr::null_mut;

use fmi_sys::fmi2::{fmi2Status_fmi2Error, fmi2Status_fmi2Warning};
use fmi_sys::fmi3::{fmi3Status_fmi3Error, fmi3Status_fmi3Warning};

const WARNING: c_uint = fmi2Status_fmi2Warning;
const ERROR: c_uint = fmi2Status_fmi2Error;
const _: () = assert!(WARNING == fmi3Status_fmi3Warning && ERROR == fmi3Status_fmi3Error);

/// The command line's first four arguments: `<Model.so> <GUID or token> <repeat>
/// <vr,vr,...>`.
pub struct Args {
    pub lib: String,
    pub id: CString,
    pub repeat: usize,
    pub vrs: Vec<u32>,
}

/// Parses the command line, the four arguments and `N` more; exits 2 with `usage` if it has
/// not as many.
pub fn args<const N: usize>(usage: &str) -> (Args, [String; N]) {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() != 4 + N {
        eprintln!("usage: {usage}");
        std::process::exit(2);
    }
    let mut it = args.into_iter();
    let mut next = || it.next().unwrap();
    let args = Args {
        lib: next(),
        id: CString::new(next()).unwrap(),
        repeat: next().parse().expect("repeat"),
        vrs: next()
            .split(',')
            .map(|v| v.parse().expect("value reference"))
            .collect(),
    };
    (args, std::array::from_fn(|_| next()))
}

/// Exits 1, saying `what` went wrong: a silently broken run must not pass as leak-free.
pub fn fail(what: &str) -> ! {
    eprintln!("{what}");
    std::process::exit(1);
}

/// Exits 1 unless the call `what` gave OK or Warning.
pub fn ok(what: &str, s: c_uint) {
    if s > WARNING {
        fail(&format!("{what} gave status {s}"));
    }
}

/// Exits 1 with `what` unless the call gave Error.
pub fn refused(what: &str, s: c_uint) {
    if s != ERROR {
        fail(what);
    }
}

type Instance = *mut c_void;
type State = *mut c_void;

/// The FMU-state calls and reset of one face; `B` is its byte type. [`state_fns!`] takes them
/// from a loaded table (`Api` or `Api3`: the fields have the same names).
pub struct StateFns<B> {
    pub reset: unsafe extern "C" fn(Instance) -> c_uint,
    pub get: unsafe extern "C" fn(Instance, *mut State) -> c_uint,
    pub set: unsafe extern "C" fn(Instance, State) -> c_uint,
    pub free: unsafe extern "C" fn(Instance, *mut State) -> c_uint,
    pub size: unsafe extern "C" fn(Instance, State, *mut usize) -> c_uint,
    pub serialize: unsafe extern "C" fn(Instance, State, *mut B, usize) -> c_uint,
    pub deserialize: unsafe extern "C" fn(Instance, *const B, usize, *mut State) -> c_uint,
}

macro_rules! state_fns {
    ($api:expr) => {
        $crate::memcheck::StateFns {
            reset: $api.reset,
            get: $api.get_fmu_state,
            set: $api.set_fmu_state,
            free: $api.free_fmu_state,
            size: $api.serialized_size,
            serialize: $api.serialize,
            deserialize: $api.deserialize,
        }
    };
}
pub(crate) use state_fns;

/// A state round trip on instance `c`: gets the state (twice, the second in place),
/// serializes it, deserializes the bytes (twice, the second in place) and sets the copy.
/// Returns the state, the copy and the bytes.
///
/// # Safety
/// `c` is a live instance of the library `f` was loaded from.
pub unsafe fn round_trip<B: Copy + Default>(
    f: &StateFns<B>,
    c: Instance,
) -> (State, State, Vec<B>) {
    // SAFETY (every call): `c` is live, as the caller promises; every pointer is valid for
    // the count passed.
    unsafe {
        let mut s: State = null_mut();
        ok("get state", (f.get)(c, &mut s));
        ok("get state again (in place)", (f.get)(c, &mut s));
        let mut size = 0usize;
        ok("size", (f.size)(c, s, &mut size));
        let mut buf = vec![B::default(); size];
        ok("serialize", (f.serialize)(c, s, buf.as_mut_ptr(), size));
        let mut d: State = null_mut();
        ok(
            "deserialize",
            (f.deserialize)(c, buf.as_ptr(), size, &mut d),
        );
        ok(
            "deserialize in place",
            (f.deserialize)(c, buf.as_ptr(), size, &mut d),
        );
        ok("set state", (f.set)(c, d));
        (s, d, buf)
    }
}

/// Sets state `s` again (the call `what`), then frees `s` and `d`, each exactly once.
///
/// # Safety
/// `c` is a live instance of the library `f` was loaded from; `s` and `d` are its states.
pub unsafe fn restore_and_free<B>(f: &StateFns<B>, c: Instance, what: &str, s: State, d: State) {
    let (mut s, mut d) = (s, d);
    // SAFETY: as the caller promises.
    unsafe {
        ok(what, (f.set)(c, s));
        ok("free state", (f.free)(c, &mut s));
        ok("free state", (f.free)(c, &mut d));
    }
}

/// Resets, checks that the first half of the serialized `bytes` is refused (it logs), and
/// resets again.
///
/// # Safety
/// `c` is a live instance of the library `f` was loaded from.
pub unsafe fn truncated_refused<B>(f: &StateFns<B>, c: Instance, bytes: &[B]) {
    // SAFETY: as the caller promises; `bytes` is readable for the half passed.
    unsafe {
        ok("reset", (f.reset)(c));
        let mut bad: State = null_mut();
        refused(
            "truncated bytes accepted",
            (f.deserialize)(c, bytes.as_ptr(), bytes.len() / 2, &mut bad),
        );
        ok("reset", (f.reset)(c));
    }
}

/// What both drivers do on a Model Exchange instance `c` after its steps: a state round trip,
/// a refused wrong number of states (`derivatives(nx - 1)`), a refused NaN state
/// (`set_states`), and refused truncated bytes between two resets.
///
/// # Safety
/// `c` is a live Model Exchange instance of the library `f` was loaded from, and the two
/// closures call that library on `c`.
pub unsafe fn exchange_error_paths<B: Copy + Default>(
    f: &StateFns<B>,
    c: Instance,
    nx: usize,
    derivatives: impl FnOnce(usize) -> c_uint,
    set_states: impl FnOnce(&[f64]) -> c_uint,
) {
    // SAFETY: as the caller promises.
    unsafe {
        let (s, d, buf) = round_trip(f, c);
        restore_and_free(f, c, "set state", s, d);
        refused("a wrong number of states was accepted", derivatives(nx - 1));
        refused("a NaN state was accepted", set_states(&vec![f64::NAN; nx]));
        truncated_refused(f, c, &buf);
    }
}

/// Prints the summary line and leaves the library `api` loaded until the process ends, as
/// in an importer: what its statics hold for the process (each model's GUID, computed once)
/// is then reachable at exit, not lost by dlclose.
pub fn finish<A>(driver: &str, args: &Args, logger_calls: usize, api: A) {
    println!(
        "{driver}: {} runs of {}, {logger_calls} logger calls",
        args.repeat, args.lib
    );
    std::mem::forget(api);
}

/// The Integer settings of `$MEMCHECK_INTEGERS` (`vr=value,vr=value`, empty or unset: none):
/// value references and values, set before every initialization so that a path the defaults
/// do not take (a robot trajectory's Cartesian path, an enumeration) is checked too.
pub fn integer_settings() -> (Vec<u32>, Vec<i64>) {
    let spec = std::env::var("MEMCHECK_INTEGERS").unwrap_or_default();
    spec.split(',')
        .filter(|s| !s.is_empty())
        .map(|s| {
            let (vr, value) = s
                .split_once('=')
                .unwrap_or_else(|| fail(&format!("MEMCHECK_INTEGERS: {s:?} is not vr=value")));
            let parse = |x: &str| x.trim().parse::<i64>().ok();
            match (parse(vr), parse(value)) {
                (Some(vr), Some(value)) if u32::try_from(vr).is_ok() => (vr as u32, value),
                _ => fail(&format!("MEMCHECK_INTEGERS: {s:?} is not vr=value")),
            }
        })
        .unzip()
}

/// The archive's `resources/` folder beside `binaries/<platform>/<id>.so` (a robot's FMU reads
/// its description there): FMI 2's URI (`file:///…/resources`) and FMI 3's path (`…/resources/`).
pub fn resources(lib: &str) -> (CString, CString) {
    let dir = std::path::Path::new(lib)
        .ancestors()
        .nth(3)
        .unwrap_or_else(|| fail("the binary is not in <archive>/binaries/<platform>/"))
        .join("resources");
    let dir = std::fs::canonicalize(&dir).unwrap_or(dir);
    let dir = dir
        .to_str()
        .unwrap_or_else(|| fail("a resource path that is not UTF-8"));
    let c = |s: String| CString::new(s).unwrap_or_else(|_| fail("a NUL in the resource path"));
    (c(format!("file://{dir}")), c(format!("{dir}/")))
}

/// What `$MEMCHECK_ME` (`nx;unknown vr,...;known vr,...[;nSeed]`) says of a Model Exchange
/// face: the number of continuous states, the unknowns (derivatives) and knowns (states,
/// inputs) of the directional derivative taken at every step, and the number of values the
/// knowns have (FMI 3's arrays; FMI 2's scalars: one per known, the default).
pub struct Exchange {
    pub nx: usize,
    pub unknowns: Vec<u32>,
    pub knowns: Vec<u32>,
    pub n_seed: usize,
}

/// `$MEMCHECK_ME`, if set and not empty.
pub fn model_exchange() -> Option<Exchange> {
    let spec = std::env::var("MEMCHECK_ME")
        .ok()
        .filter(|s| !s.is_empty())?;
    let bad = || -> ! {
        fail(&format!(
            "MEMCHECK_ME: {spec:?} is not nx;vr,...;vr,...[;nSeed]"
        ))
    };
    let parts: Vec<&str> = spec.split(';').collect();
    let (nx, unknowns, knowns, n_seed) = match parts[..] {
        [nx, u, k] => (nx, u, k, None),
        [nx, u, k, n] => (nx, u, k, Some(n)),
        _ => bad(),
    };
    let vrs = |s: &str| -> Vec<u32> {
        s.split(',')
            .map(|v| v.trim().parse().unwrap_or_else(|_| bad()))
            .collect()
    };
    let knowns = vrs(knowns);
    Some(Exchange {
        nx: nx.trim().parse().unwrap_or_else(|_| bad()),
        unknowns: vrs(unknowns),
        n_seed: n_seed.map_or(knowns.len(), |n| n.trim().parse().unwrap_or_else(|_| bad())),
        knowns,
    })
}
