//! The FMI logger for tests: `fmi2CallbackLogger` is C-variadic
//! (`logger(env, name, status, category, format, ...)`). Stable Rust can call and declare such
//! a function but not define one, so the logger itself is a few lines of C (`src/logger.c`)
//! that format the message with the C library's `vsnprintf` and hand the text to a Rust
//! [`Receiver`]. Any format with any arguments is formatted correctly, on any platform.
//!
//! The `componentEnvironment` is a [`Sink`]: a `#[repr(C)]` head (a magic number and the
//! receiving function) followed by the receiver. The C side checks the magic before it calls
//! anything, so a foreign or null environment is reported on stderr, never dereferenced as
//! ours.

use std::ffi::{CStr, c_char, c_void};
use std::ops::Deref;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use fmi_sys::fmi2::*;

/// Must match `ASTSMC_TESTKIT_MAGIC` in src/logger.c.
const MAGIC: u64 = 0x534b_4e49_534b_4e49;

unsafe extern "C" {
    /// The C logger (src/logger.c), with exactly the type of `fmi2CallbackLogger`'s function.
    fn astsmc_testkit_logger(
        env: fmi2ComponentEnvironment,
        name: fmi2String,
        status: fmi2Status,
        category: fmi2String,
        format: fmi2String,
        ...
    );
}

/// The kit's logger, to put in `fmi2CallbackFunctions::logger`; its `componentEnvironment`
/// must be a [`Sink`] ([`Sink::callbacks`] fills in both).
pub fn logger() -> fmi2CallbackLogger {
    Some(astsmc_testkit_logger)
}

/// One logger call: the fixed arguments and the message formatted from `format` and the
/// variadic arguments (FMI 2), or the message as passed (FMI 3, which has neither `name` nor
/// `format`: both `None`). Strings are `None` where the FMU passed NULL (`message` also where
/// the C library could not format).
#[derive(Clone, Copy, Debug)]
pub struct LogCall<'a> {
    pub name: Option<&'a CStr>,
    pub status: fmi2Status,
    pub category: Option<&'a CStr>,
    pub format: Option<&'a CStr>,
    pub message: Option<&'a CStr>,
}

/// What a [`Sink`] does with each logger call. It runs inside the FMU's call: a panic here
/// aborts the process (it may not unwind through the C frames).
pub trait Receiver: Sync {
    fn receive(&self, call: &LogCall);
}

type ReceiveFn = unsafe extern "C" fn(
    *mut c_void,
    *const c_char,
    fmi2Status,
    *const c_char,
    *const c_char,
    *const c_char,
);

/// Where one instance's logger calls go: its address is the `componentEnvironment`. Boxed so
/// that the address stays put; it must outlive every instance given its callbacks.
#[repr(C)]
pub struct Sink<R> {
    magic: u64,
    receive: ReceiveFn,
    receiver: R,
}

impl<R: Receiver> Sink<R> {
    pub fn new(receiver: R) -> Box<Sink<R>> {
        Box::new(Sink {
            magic: MAGIC,
            receive: receive::<R>,
            receiver,
        })
    }

    /// The `componentEnvironment` to pass with [`logger()`].
    pub fn env(&self) -> fmi2ComponentEnvironment {
        self as *const Sink<R> as *mut c_void
    }

    /// Callbacks with the kit's logger and this sink; no memory callbacks (FMI 2.0 lets the
    /// FMU use its own allocator), no stepFinished.
    pub fn callbacks(&self) -> fmi2CallbackFunctions {
        fmi2CallbackFunctions {
            logger: logger(),
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: self.env(),
        }
    }
}

impl<R> Deref for Sink<R> {
    type Target = R;
    fn deref(&self) -> &R {
        &self.receiver
    }
}

/// The kit's FMI 3 `logMessage` callback, whose `instanceEnvironment` must be a [`Sink<R>`]
/// ([`Sink::env`]). FMI 3's logger is not variadic: the message arrives formatted.
pub fn logger3<R: Receiver>() -> fmi_sys::fmi3::fmi3LogMessageCallback {
    Some(log_message3::<R>)
}

unsafe extern "C" fn log_message3<R: Receiver>(
    env: fmi_sys::fmi3::fmi3InstanceEnvironment,
    status: fmi_sys::fmi3::fmi3Status,
    category: fmi_sys::fmi3::fmi3String,
    message: fmi_sys::fmi3::fmi3String,
) {
    if env.is_null() || !(env as usize).is_multiple_of(std::mem::align_of::<Sink<R>>()) {
        eprintln!("astsmc_testkit: logMessage called with a foreign instanceEnvironment");
        return;
    }
    // SAFETY: a non-null, aligned environment given to the FMU by a test is a live Sink<R>
    // (repr(C), magic first); the magic is read before anything else.
    let sink = unsafe { &*(env as *const Sink<R>) };
    if sink.magic != MAGIC {
        eprintln!("astsmc_testkit: logMessage called with a foreign instanceEnvironment");
        return;
    }
    // SAFETY: the FMU's strings, null or NUL-terminated, live for this call.
    let (category, message) = unsafe { (c_str(category), c_str(message)) };
    sink.deliver(&LogCall {
        name: None,
        status,
        category,
        format: None,
        message,
    });
}

/// `p` as a C string, or `None` if null.
///
/// # Safety
/// `p` is null or a NUL-terminated string that outlives `'a`.
unsafe fn c_str<'a>(p: *const c_char) -> Option<&'a CStr> {
    // SAFETY: as the caller promises.
    (!p.is_null()).then(|| unsafe { CStr::from_ptr(p) })
}

impl<R: Receiver> Sink<R> {
    /// Hands one call to the receiver; a panic there aborts, as it may not unwind into the
    /// FMU's C frames.
    fn deliver(&self, call: &LogCall) {
        let r =
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| self.receiver.receive(call)));
        if r.is_err() {
            eprintln!("astsmc_testkit: a logger receiver panicked; aborting");
            std::process::abort();
        }
    }
}

/// Called by src/logger.c with the sink whose `receive` field is this very instantiation.
unsafe extern "C" fn receive<R: Receiver>(
    env: *mut c_void,
    name: *const c_char,
    status: fmi2Status,
    category: *const c_char,
    format: *const c_char,
    message: *const c_char,
) {
    // SAFETY: the C side calls this only through the `receive` field of a live Sink<R>
    // (magic checked), and `env` is that sink's address; each string is null or
    // NUL-terminated and lives for this call (the FMU's arguments, or the C side's formatted
    // buffer).
    let (sink, call) = unsafe {
        let call = LogCall {
            name: c_str(name),
            status,
            category: c_str(category),
            format: c_str(format),
            message: c_str(message),
        };
        (&*(env as *const Sink<R>), call)
    };
    sink.deliver(&call);
}

/// One logger call, as owned strings.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Record {
    pub name: Option<String>,
    pub status: fmi2Status,
    pub category: Option<String>,
    /// The format string as passed.
    pub fmt: Option<String>,
    /// The message formatted from `fmt` and the variadic arguments.
    pub message: Option<String>,
}

impl From<&LogCall<'_>> for Record {
    fn from(c: &LogCall) -> Record {
        let s = |p: Option<&CStr>| p.map(|t| t.to_string_lossy().into_owned());
        Record {
            name: s(c.name),
            status: c.status,
            category: s(c.category),
            fmt: s(c.format),
            message: s(c.message),
        }
    }
}

/// Keeps every call, in order.
#[derive(Default)]
pub struct Recorder {
    pub recs: Mutex<Vec<Record>>,
}

impl Recorder {
    /// A copy of the calls so far.
    pub fn records(&self) -> Vec<Record> {
        self.recs.lock().unwrap().clone()
    }
    pub fn len(&self) -> usize {
        self.recs.lock().unwrap().len()
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

impl Receiver for Recorder {
    fn receive(&self, call: &LogCall) {
        if let Ok(mut recs) = self.recs.lock() {
            recs.push(call.into());
        }
    }
}

/// Counts the calls; allocates nothing.
#[derive(Default)]
pub struct Counter {
    calls: AtomicUsize,
}

impl Counter {
    pub fn count(&self) -> usize {
        self.calls.load(Ordering::Relaxed)
    }
}

impl Receiver for Counter {
    fn receive(&self, _call: &LogCall) {
        self.calls.fetch_add(1, Ordering::Relaxed);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::ffi::c_int;

    /// Calls the logger function pointer as an FMU would, variadically.
    fn log(env: fmi2ComponentEnvironment, format: &CStr, text: &CStr, n: c_int) {
        let f = logger().unwrap();
        // SAFETY: the arguments match the format ("%s" a C string, "%d" an int); `env` is a
        // live Sink or a foreign pointer the C side must refuse.
        unsafe {
            f(
                env,
                c"inst".as_ptr(),
                fmi2Status_fmi2Warning,
                c"logStatusWarning".as_ptr(),
                format.as_ptr(),
                text.as_ptr(),
                n,
            )
        }
    }

    #[test]
    fn format_arguments_are_formatted_by_the_c_library() {
        let sink = Sink::new(Recorder::default());
        log(sink.env(), c"%s has %d joints", c"TwoLinkArm", 2);
        log(sink.env(), c"[%-4s|%5d] %%", c"ab", -17);
        let r = sink.records();
        assert_eq!(r.len(), 2);
        assert_eq!(r[0].message.as_deref(), Some("TwoLinkArm has 2 joints"));
        assert_eq!(r[0].fmt.as_deref(), Some("%s has %d joints"));
        assert_eq!(r[0].name.as_deref(), Some("inst"));
        assert_eq!(r[0].category.as_deref(), Some("logStatusWarning"));
        assert_eq!(r[0].status, fmi2Status_fmi2Warning);
        assert_eq!(r[1].message.as_deref(), Some("[ab  |  -17] %"));
    }

    #[test]
    fn a_message_longer_than_the_stack_buffer_arrives_whole() {
        let sink = Sink::new(Recorder::default());
        let long = std::ffi::CString::new("x".repeat(5000)).unwrap();
        log(sink.env(), c"%s/%d", &long, 7);
        let m = sink.records()[0].message.clone().unwrap();
        assert_eq!(m.len(), 5002);
        assert!(m.starts_with("xxx") && m.ends_with("x/7"));
    }

    #[test]
    fn a_foreign_environment_reaches_no_receiver() {
        let sink = Sink::new(Counter::default());
        let mut other = [0u64; 4];
        log(other.as_mut_ptr().cast(), c"%s %d", c"a", 1);
        log(std::ptr::null_mut(), c"%s %d", c"a", 1);
        log(sink.env(), c"%s %d", c"a", 1);
        assert_eq!(sink.count(), 1);
    }
}
