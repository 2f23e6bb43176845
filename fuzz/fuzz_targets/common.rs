//! Shared by the fuzz targets: a logger that enforces the layer's logging contract, the
//! callbacks, a byte reader, and what both call-sequence drivers do alike (the instance pool,
//! FMU states, value references), over either face's C functions.
#![allow(dead_code)]

use std::ffi::{c_char, c_void};
use std::marker::PhantomData;
use std::ptr::{null, null_mut};
use std::sync::{Mutex, OnceLock};

use astsmc_testkit::{LogCall, ModelInfo, Receiver, Sink, logger3, stage_robot};
use fmi_sys::fmi2::*;

/// Aborts (a finding) if the FMU logs with a format other than "%s", or logs a caught panic:
/// every panic inside the layer is a bug even though the host survives it.
struct Strict;

impl Receiver for Strict {
    fn receive(&self, call: &LogCall) {
        if let Some(format) = call.format
            && format != c"%s"
        {
            finding(&format!(
                "logger called with the format {format:?}, not \"%s\""
            ));
        }
        strict_text(call, call.format.is_some(), "logger");
    }
}

/// What both faces' loggers must get: a category and a text, never of a caught panic
/// (`formatted`: whatever else the face's contract asks was there).
fn strict_text(call: &LogCall, formatted: bool, what: &str) {
    let (true, Some(_), Some(text)) = (formatted, call.category, call.message) else {
        finding(&format!("{what} called without a format, category or text"));
    };
    let t = text.to_string_lossy();
    if t.contains("panic") {
        finding(&format!("the layer caught a panic: {t}"));
    }
}

fn finding(why: &str) -> ! {
    eprintln!("{why}");
    std::process::abort();
}

/// Callbacks with the kit's logger and the strict receiver, one set for the process, so
/// that they outlive the instances kept across inputs. In a static, not a thread-local:
/// LeakSanitizer does not scan thread-local storage and would report what they point to.
pub fn callbacks() -> &'static fmi2CallbackFunctions {
    struct Shared(fmi2CallbackFunctions);
    // SAFETY: never written after creation; the environment it points to is a leaked
    // Sink<Strict>, which is Sync.
    unsafe impl Sync for Shared {}
    // SAFETY: as above: read-only, pointing to Send + Sync data that lives forever.
    unsafe impl Send for Shared {}
    static SHARED: OnceLock<Shared> = OnceLock::new();
    &SHARED
        .get_or_init(|| Shared(Box::leak(Sink::new(Strict)).callbacks()))
        .0
}

/// The FMI 3 logger's contract: a category and a text every time, never a caught panic (FMI 3
/// passes the message formatted: there is no format to check).
struct Strict3;

impl Receiver for Strict3 {
    fn receive(&self, call: &LogCall) {
        strict_text(call, true, "logMessage");
    }
}

/// The FMI 3 logger and its environment (a leaked `Sink<Strict3>`, one for the process).
pub fn logger3_env() -> (
    fmi_sys::fmi3::fmi3LogMessageCallback,
    fmi_sys::fmi3::fmi3InstanceEnvironment,
) {
    struct Env(usize);
    static ENV: OnceLock<Env> = OnceLock::new();
    let env = ENV.get_or_init(|| Env(Box::leak(Sink::new(Strict3)) as *const _ as usize));
    (
        logger3::<Strict3>(),
        env.0 as fmi_sys::fmi3::fmi3InstanceEnvironment,
    )
}

/// The robot models both call-sequence drivers instantiate (a PUMA 560 arm, a Panda
/// controller, a UR5 trajectory), each staged in its resources folder under
/// `fuzz/target/<folder>/` and returned with it. Not a temporary folder: statics are never
/// dropped, so it would outlive the process; each driver its own `folder`, as two runs may
/// be rewriting them at once.
pub fn robot_targets(folder: &str) -> Vec<(ModelInfo, std::path::PathBuf)> {
    [
        ("puma560", "robot-arm", "Puma560Arm"),
        ("panda", "robot-controller", "SlidingModeController"),
        ("ur5", "robot-trajectory", "JointTrajectory"),
    ]
    .into_iter()
    .map(|(robot, family, id)| {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("target")
            .join(folder)
            .join(format!("{robot}-{family}"));
        std::fs::create_dir_all(&dir).expect("a folder under fuzz/target");
        (stage_robot(robot, family, id, &dir), dir)
    })
    .collect()
}

/// Reads the fuzz input front to back; past its end everything is zero.
pub struct Bytes<'a> {
    /// What is not read yet.
    unread: &'a [u8],
}

impl<'a> Bytes<'a> {
    pub fn new(data: &'a [u8]) -> Self {
        Self { unread: data }
    }
    pub fn done(&self) -> bool {
        self.unread.is_empty()
    }
    pub fn u8(&mut self) -> u8 {
        let Some((&b, rest)) = self.unread.split_first() else {
            return 0;
        };
        self.unread = rest;
        b
    }
    pub fn u32(&mut self) -> u32 {
        u32::from_le_bytes([self.u8(), self.u8(), self.u8(), self.u8()])
    }
    pub fn f64_raw(&mut self) -> f64 {
        let mut b = [0u8; 8];
        for x in &mut b {
            *x = self.u8();
        }
        f64::from_le_bytes(b)
    }
    /// A Real argument: mostly plausible values, sometimes special or raw bits.
    pub fn real(&mut self) -> f64 {
        match self.u8() % 12 {
            0 => self.f64_raw(),
            1 => f64::NAN,
            2 => f64::INFINITY,
            3 => f64::NEG_INFINITY,
            4 => 1e308,
            5 => -1e308,
            6 => 0.0,
            7 => -0.0,
            8 => 5e-324,
            _ => (self.u8() as f64 - 128.0) / 16.0,
        }
    }
    pub fn rest(&mut self) -> &'a [u8] {
        std::mem::take(&mut self.unread)
    }
}

/// The most instances an input holds at once.
pub const MAX_INSTANCES: usize = 3;

/// An instance or an FMU state of either face (both are `void*` in C).
pub type Handle = *mut c_void;

/// Instances left by earlier inputs, reset, by key (model and flags): a driver takes one
/// instead of instantiating when it would instantiate with valid arguments, which saves the
/// model's construction (for a described model, reading its files and checking its GUID).
/// Handles are kept as addresses: an instance may move between threads, used by one at a time.
pub struct Pool<K>(Mutex<Vec<(K, usize)>>);

impl<K: PartialEq> Pool<K> {
    pub const fn new() -> Self {
        Self(Mutex::new(Vec::new()))
    }

    pub fn take(&self, key: &K) -> Option<Handle> {
        let mut pool = self.0.lock().unwrap();
        let i = pool.iter().position(|(k, _)| k == key)?;
        Some(pool.swap_remove(i).1 as Handle)
    }

    /// Keeps `c` for a later input if the pool holds fewer than `per_key` of its key and
    /// `reset` brings it back to the state instantiation leaves; frees it otherwise. Room per
    /// key, not in all: with a total, instances of the common keys filled the pool and a
    /// described model's came back to a full one, so that most of them were made afresh
    /// (call_sequences3 spent two thirds of its time instantiating).
    pub fn keep(
        &self,
        key: K,
        c: Handle,
        per_key: usize,
        reset: impl FnOnce(Handle) -> bool,
        free: impl FnOnce(Handle),
    ) {
        let mut pool = self.0.lock().unwrap();
        if pool.iter().filter(|(k, _)| *k == key).count() < per_key && reset(c) {
            pool.push((key, c as usize));
        } else {
            free(c);
        }
    }
}

/// The FMU-state functions of one face, as the drivers call them.
pub trait StateCalls {
    fn get(c: Handle, s: &mut Handle) -> bool;
    fn set(c: Handle, s: Handle);
    fn free(c: Handle, s: &mut Handle) -> bool;
    fn size(c: Handle, s: Handle, size: &mut usize) -> bool;
    fn serialize(c: Handle, s: Handle, buf: &mut [u8], give: usize);
    fn deserialize(c: Handle, buf: &[u8], d: &mut Handle) -> bool;
}

/// The FMU states an input holds, and the input's operations on them.
pub struct States<F>(Vec<Handle>, PhantomData<F>);

impl<F: StateCalls> States<F> {
    pub fn new() -> Self {
        Self(Vec::new(), PhantomData)
    }

    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    pub fn first(&self) -> Option<Handle> {
        self.0.first().copied()
    }

    fn pick(&self, b: &mut Bytes) -> usize {
        b.u8() as usize % self.0.len()
    }

    /// Gets a new state (at most 4, mostly) or overwrites one the input holds.
    pub fn get(&mut self, c: Handle, b: &mut Bytes) {
        if self.0.len() < 4 || b.u8() & 1 == 0 {
            let mut s = if !self.0.is_empty() && b.u8() & 1 == 1 {
                self.0[self.pick(b)]
            } else {
                null_mut()
            };
            let fresh = s.is_null();
            if F::get(c, &mut s) && fresh {
                self.0.push(s);
            }
        }
    }

    pub fn set(&self, c: Handle, b: &mut Bytes) {
        F::set(c, self.0[self.pick(b)]);
    }

    pub fn free(&mut self, c: Handle, b: &mut Bytes) {
        let k = self.pick(b);
        let mut s = self.0[k];
        if F::free(c, &mut s) && s.is_null() {
            self.0.swap_remove(k);
        }
    }

    /// Serializes a state, into a buffer cut short or not, flips a byte or not, and
    /// deserializes it again.
    pub fn round_trip(&mut self, c: Handle, b: &mut Bytes) {
        let s = self.0[self.pick(b)];
        let mut size = 0usize;
        if F::size(c, s, &mut size) {
            let mut out = Out::new(0u8, size);
            let cut = b.u8() as usize;
            let give = if cut < 200 {
                size
            } else {
                size.saturating_sub(cut - 199)
            };
            F::serialize(c, s, out.values_mut(), give);
            let buf = out.values_mut();
            if buf[give..].iter().any(|&x| x != 0) {
                finding("a state was serialized past the size it was given");
            }
            if b.u8() & 1 == 1 && !buf.is_empty() {
                let at = b.u32() as usize % buf.len();
                buf[at] ^= b.u8();
            }
            let mut d: Handle = null_mut();
            if F::deserialize(c, buf, &mut d) {
                self.0.push(d);
            }
        }
    }

    /// Frees every state through `c` (an instance of the input).
    pub fn free_all(&mut self, c: Handle) {
        for mut s in self.0.drain(..) {
            F::free(c, &mut s);
        }
    }

    /// Frees every state at the end of an input, so that a leak is a finding: through the
    /// first instance if there is one, else through one made for it.
    pub fn release(
        &mut self,
        first: Option<Handle>,
        make: impl FnOnce() -> Handle,
        free_instance: impl FnOnce(Handle),
    ) {
        match first {
            Some(c) => self.free_all(c),
            None if !self.0.is_empty() => {
                let c = make();
                self.free_all(c);
                free_instance(c);
            }
            None => {}
        }
    }
}

/// `n` value references (0..=3): mostly of the instance's (`nv` of them, and `extra` past its
/// last), sometimes any 32-bit number.
pub fn value_refs(b: &mut Bytes, n: usize, nv: u32, extra: u32) -> Vec<u32> {
    let mut vrs: Vec<u32> = (0..n)
        .map(|_| match b.u8() % 8 {
            0 => b.u32(),
            _ => b.u8() as u32 % (nv + extra),
        })
        .collect();
    // Exactly n long, so that AddressSanitizer sees a read past the end.
    vrs.shrink_to_fit();
    vrs
}

/// A value an output array's guards hold: one a get is unlikely to write (for `bool`, whose
/// two values both are, only a `true` past the end shows).
pub trait Guard: Copy + PartialEq {
    const GUARD: Self;
}

macro_rules! guards {
    ($($t:ty = $v:expr),* $(,)?) => { $(impl Guard for $t { const GUARD: Self = $v; })* };
}
guards!(
    f64 = -1.234_567_890_123e-297, f32 = -1.234_567e-37,
    i8 = -91, u8 = 0xa5, i16 = -23_131, u16 = 0xa5a5, i32 = -1_515_870_811, u32 = 0xa5a5_a5a5,
    i64 = -6_510_615_555_426_900_571, u64 = 0xa5a5_a5a5_a5a5_a5a5, usize = 0xa5a5_a5a5_a5a5,
    bool = true,
    *const c_char = std::ptr::without_provenance(0xa5a5_a5a0),
    *const u8 = std::ptr::without_provenance(0xa5a5_a5a0),
);

/// How many guards follow an output array's values.
const GUARDS: usize = 4;

/// An output array for a get: the `n` values the FMU is told of, then guards, checked when
/// the array is dropped. A write past the `n` values is a finding in every build; the fast
/// build (no AddressSanitizer, scripts/fuzz.sh) would not see it otherwise, and under the
/// sanitizer such a write stays inside the allocation.
pub struct Out<T: Guard> {
    v: Vec<T>,
    n: usize,
}

impl<T: Guard> Out<T> {
    pub fn new(fill: T, n: usize) -> Self {
        let mut v = Vec::with_capacity(n + GUARDS);
        v.resize(n, fill);
        v.resize(n + GUARDS, T::GUARD);
        Self { v, n }
    }
    pub fn as_mut_ptr(&mut self) -> *mut T {
        self.v.as_mut_ptr()
    }
    pub fn as_ptr(&self) -> *const T {
        self.v.as_ptr()
    }
    pub fn values(&self) -> &[T] {
        &self.v[..self.n]
    }
    pub fn values_mut(&mut self) -> &mut [T] {
        &mut self.v[..self.n]
    }
}

impl<T: Guard> Drop for Out<T> {
    fn drop(&mut self) {
        if self.v[self.n..].iter().any(|g| *g != T::GUARD) {
            finding(&format!(
                "a call wrote past the {} values of the array it was given",
                self.n
            ));
        }
    }
}

/// Reads every string a successful get returned to its terminating NUL, so that
/// AddressSanitizer reports a pointer into freed or foreign memory.
pub fn read_strings(got: &[*const c_char]) {
    for &p in got {
        if p.is_null() {
            finding("a string get succeeded and returned NULL");
        }
        // SAFETY: a successful get promises a NUL-terminated string, valid until the next
        // call on the instance; if the FMU broke that promise, the sanitizer reports it here.
        let _ = unsafe { std::ffi::CStr::from_ptr(p) }.to_bytes().len();
    }
}

/// Debug-logging categories: known, unknown (with a format directive) and NULL.
pub const CATEGORIES: [*const c_char; 4] = [
    c"logAll".as_ptr(),
    c"logCalls".as_ptr(),
    c"nonsense%s".as_ptr(),
    null(),
];

/// A [`StateCalls`] named `$name` over one face's six FMU-state functions, which succeed when
/// they return `$ok`.
#[allow(unused_macros)] // deserialize_state shares this file and has no use for it
macro_rules! state_calls {
    ($name:ident, $ok:expr, $get:ident, $set:ident, $free:ident, $size:ident, $ser:ident, $de:ident) => {
        struct $name;

        impl common::StateCalls for $name {
            fn get(c: Handle, s: &mut Handle) -> bool {
                $get(c, s) == $ok
            }
            fn set(c: Handle, s: Handle) {
                $set(c, s);
            }
            fn free(c: Handle, s: &mut Handle) -> bool {
                $free(c, s) == $ok
            }
            fn size(c: Handle, s: Handle, size: &mut usize) -> bool {
                $size(c, s, size) == $ok
            }
            fn serialize(c: Handle, s: Handle, buf: &mut [u8], give: usize) {
                $ser(c, s, buf.as_mut_ptr().cast(), give);
            }
            fn deserialize(c: Handle, buf: &[u8], d: &mut Handle) -> bool {
                $de(c, buf.as_ptr().cast(), buf.len(), d) == $ok
            }
        }
    };
}
#[allow(unused_imports)]
pub(crate) use state_calls;
