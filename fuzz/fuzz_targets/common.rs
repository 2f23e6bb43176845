//! Shared by the fuzz targets: a logger that enforces the layer's logging contract, the
//! callbacks, and a byte reader.
#![allow(dead_code)]

use std::sync::OnceLock;

use astsmc_testkit::{LogCall, Receiver, Sink, logger3};
use fmi_sys::fmi2::*;

/// Aborts (a finding) if the FMU logs with a format other than "%s", or logs a caught panic:
/// every panic inside the layer is a bug even though the host survives it.
struct Strict;

impl Receiver for Strict {
    fn receive(&self, call: &LogCall) {
        let (Some(format), Some(_), Some(text)) = (call.format, call.category, call.message) else {
            eprintln!("logger called without a format, category or text");
            std::process::abort();
        };
        if format != c"%s" {
            eprintln!("logger called with the format {format:?}, not \"%s\"");
            std::process::abort();
        }
        let t = text.to_string_lossy();
        if t.contains("panic") {
            eprintln!("the layer caught a panic: {t}");
            std::process::abort();
        }
    }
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
        let (Some(_), Some(text)) = (call.category, call.message) else {
            eprintln!("logMessage called without a category or text");
            std::process::abort();
        };
        let t = text.to_string_lossy();
        if t.contains("panic") {
            eprintln!("the layer caught a panic: {t}");
            std::process::abort();
        }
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

/// Reads the fuzz input front to back; past its end everything is zero.
pub struct Bytes<'a> {
    data: &'a [u8],
    pos: usize,
}

impl<'a> Bytes<'a> {
    pub fn new(data: &'a [u8]) -> Self {
        Self { data, pos: 0 }
    }
    pub fn done(&self) -> bool {
        self.pos >= self.data.len()
    }
    pub fn u8(&mut self) -> u8 {
        let b = self.data.get(self.pos).copied().unwrap_or(0);
        self.pos += 1;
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
        let r = self.data.get(self.pos..).unwrap_or(&[]);
        self.pos = self.data.len();
        r
    }
}
