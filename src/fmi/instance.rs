//! One FMU instance: the FMI 2.0 Co-Simulation state machine, argument checks and the
//! dispatch to a model, all in safe Rust. The C ABI in [`super::ffi`] only converts pointers
//! into the slices and strings used here.

use std::any::Any;

use super::codec::{self, StateReader, StateWriter};
use super::model::{
    Causality, Diagnostics, FmuModel, ScalarVariable, SetPhase, VarDecl, VarType, scalar_name,
    scalar_variables,
};
use super::values::Values;

/// FMI 2.0 status codes, as returned across the C ABI.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Status {
    Ok,
    Warning,
    Discard,
    Error,
    Fatal,
}

/// The states of the FMI 2.0 Co-Simulation state machine (the standard's figure 4.2.4;
/// "start/end" is the absence of an instance).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MachineState {
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
    Fatal,
}

impl MachineState {
    const fn bit(self) -> u16 {
        1 << (self as u16)
    }
}

/// Sets of states, as in the standard's table of allowed calls.
mod mask {
    use super::MachineState::*;

    pub const INSTANTIATED: u16 = Instantiated.bit();
    pub const INIT: u16 = InitializationMode.bit();
    pub const STEP_COMPLETE: u16 = StepComplete.bit();
    pub const STEP_FAILED: u16 = StepFailed.bit();
    pub const STEP_CANCELED: u16 = StepCanceled.bit();
    pub const TERMINATED: u16 = Terminated.bit();
    pub const ERROR: u16 = Error.bit();
    /// Every state with an instance but `fatal`.
    pub const ANY_BUT_FATAL: u16 =
        INSTANTIATED | INIT | STEP_COMPLETE | STEP_FAILED | STEP_CANCELED | TERMINATED | ERROR;
    pub const GET: u16 = INIT | STEP_COMPLETE | STEP_FAILED | STEP_CANCELED | TERMINATED | ERROR;
    pub const SET: u16 = INSTANTIATED | INIT | STEP_COMPLETE;
    pub const STATUS: u16 = STEP_COMPLETE | STEP_FAILED | TERMINATED;
}

/// Every FMI 2.0 CS function that takes an instance, with the states it may be called in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Call {
    SetDebugLogging,
    FreeInstance,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    GetReal,
    GetInteger,
    GetBoolean,
    GetString,
    SetReal,
    SetInteger,
    SetBoolean,
    SetString,
    GetFmuState,
    SetFmuState,
    FreeFmuState,
    SerializedFmuStateSize,
    SerializeFmuState,
    DeSerializeFmuState,
    GetDirectionalDerivative,
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    DoStep,
    CancelStep,
    GetStatus,
    GetRealStatus,
    GetIntegerStatus,
    GetBooleanStatus,
    GetStringStatus,
}

impl Call {
    /// The C name, for log messages.
    pub fn name(self) -> &'static str {
        match self {
            Call::SetDebugLogging => "fmi2SetDebugLogging",
            Call::FreeInstance => "fmi2FreeInstance",
            Call::SetupExperiment => "fmi2SetupExperiment",
            Call::EnterInitializationMode => "fmi2EnterInitializationMode",
            Call::ExitInitializationMode => "fmi2ExitInitializationMode",
            Call::Terminate => "fmi2Terminate",
            Call::Reset => "fmi2Reset",
            Call::GetReal => "fmi2GetReal",
            Call::GetInteger => "fmi2GetInteger",
            Call::GetBoolean => "fmi2GetBoolean",
            Call::GetString => "fmi2GetString",
            Call::SetReal => "fmi2SetReal",
            Call::SetInteger => "fmi2SetInteger",
            Call::SetBoolean => "fmi2SetBoolean",
            Call::SetString => "fmi2SetString",
            Call::GetFmuState => "fmi2GetFMUstate",
            Call::SetFmuState => "fmi2SetFMUstate",
            Call::FreeFmuState => "fmi2FreeFMUstate",
            Call::SerializedFmuStateSize => "fmi2SerializedFMUstateSize",
            Call::SerializeFmuState => "fmi2SerializeFMUstate",
            Call::DeSerializeFmuState => "fmi2DeSerializeFMUstate",
            Call::GetDirectionalDerivative => "fmi2GetDirectionalDerivative",
            Call::SetRealInputDerivatives => "fmi2SetRealInputDerivatives",
            Call::GetRealOutputDerivatives => "fmi2GetRealOutputDerivatives",
            Call::DoStep => "fmi2DoStep",
            Call::CancelStep => "fmi2CancelStep",
            Call::GetStatus => "fmi2GetStatus",
            Call::GetRealStatus => "fmi2GetRealStatus",
            Call::GetIntegerStatus => "fmi2GetIntegerStatus",
            Call::GetBooleanStatus => "fmi2GetBooleanStatus",
            Call::GetStringStatus => "fmi2GetStringStatus",
        }
    }

    /// The states in which the standard allows this call (FMI 2.0.4, section 4.2.4).
    pub fn allowed(self) -> u16 {
        use mask::*;
        match self {
            Call::SetDebugLogging => ANY_BUT_FATAL,
            Call::FreeInstance | Call::Reset => ANY_BUT_FATAL,
            Call::SetupExperiment | Call::EnterInitializationMode => INSTANTIATED,
            Call::ExitInitializationMode => INIT,
            Call::Terminate => STEP_COMPLETE | STEP_FAILED,
            Call::GetReal | Call::GetInteger | Call::GetBoolean | Call::GetString => GET,
            Call::SetReal => SET,
            Call::SetInteger | Call::SetBoolean | Call::SetString => SET,
            Call::GetFmuState
            | Call::SetFmuState
            | Call::FreeFmuState
            | Call::SerializedFmuStateSize
            | Call::SerializeFmuState
            | Call::DeSerializeFmuState => ANY_BUT_FATAL,
            Call::GetDirectionalDerivative => GET,
            Call::SetRealInputDerivatives => SET,
            Call::GetRealOutputDerivatives => {
                STEP_COMPLETE | STEP_FAILED | STEP_CANCELED | TERMINATED | ERROR
            }
            Call::DoStep => STEP_COMPLETE,
            // Only while a step is in progress, which never happens: this FMU steps synchronously.
            Call::CancelStep => 0,
            Call::GetStatus
            | Call::GetRealStatus
            | Call::GetIntegerStatus
            | Call::GetBooleanStatus
            | Call::GetStringStatus => STATUS,
        }
    }
}

/// Log categories declared in every modelDescription, in this order.
pub const LOG_CATEGORIES: &[(&str, &str)] = &[
    (
        "logEvents",
        "Model messages: initialization diagnostics such as the gain condition",
    ),
    (
        "logStatusWarning",
        "Messages of calls that return fmi2Warning (always passed to the logger)",
    ),
    (
        "logStatusError",
        "Messages of calls that return fmi2Error (always passed to the logger)",
    ),
    (
        "logStatusFatal",
        "Messages of calls that return fmi2Fatal (always passed to the logger)",
    ),
    ("logCalls", "Every FMI function call with its arguments"),
    ("logAll", "All of the above"),
];

/// Index into [`LOG_CATEGORIES`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Category {
    Events = 0,
    Warning = 1,
    Error = 2,
    Fatal = 3,
    Calls = 4,
}

impl Category {
    pub fn name(self) -> &'static str {
        LOG_CATEGORIES[self as usize].0
    }
}

/// Where log messages go: the importer's logger, or a buffer in tests.
pub trait LogSink {
    fn log(&self, status: Status, category: Category, message: &str);
}

/// A model behind the layer, with its variable values; type-erased so that one `Instance`
/// type and one set of C functions serve every model.
pub trait ModelHost: Send {
    fn decls(&self) -> &'static [VarDecl];
    fn values(&self) -> &Values;
    fn values_mut(&mut self) -> &mut Values;
    fn reset(&mut self);
    fn setup_experiment(&mut self, tolerance: Option<f64>, start_time: f64);
    fn initialize(&mut self, time: f64, diag: &mut dyn Diagnostics) -> Result<(), String>;
    fn update_outputs(&mut self, time: f64);
    fn do_step(&mut self, time: f64, h: f64) -> Result<(), String>;
    fn save_state(&self, w: &mut StateWriter);
    fn load_state(&mut self, r: &mut StateReader) -> Result<(), String>;
    fn clone_box(&self) -> Box<dyn ModelHost>;
    /// Copies `other` into `self` if both host the same model.
    fn assign_from(&mut self, other: &dyn ModelHost) -> bool;
    fn as_any(&self) -> &dyn Any;
}

/// The generic host of one [`FmuModel`].
#[derive(Clone)]
pub struct Host<M: FmuModel> {
    model: M,
    values: Values,
}

impl<M: FmuModel> Host<M> {
    pub fn new() -> Self {
        let values = Values::from_start(M::VARIABLES);
        Self {
            model: M::new(&values),
            values,
        }
    }
}

impl<M: FmuModel> Default for Host<M> {
    fn default() -> Self {
        Self::new()
    }
}

impl<M: FmuModel> ModelHost for Host<M> {
    fn decls(&self) -> &'static [VarDecl] {
        M::VARIABLES
    }
    fn values(&self) -> &Values {
        &self.values
    }
    fn values_mut(&mut self) -> &mut Values {
        &mut self.values
    }
    fn reset(&mut self) {
        *self = Self::new();
    }
    fn setup_experiment(&mut self, tolerance: Option<f64>, start_time: f64) {
        self.model.setup_experiment(tolerance, start_time);
    }
    fn initialize(&mut self, time: f64, diag: &mut dyn Diagnostics) -> Result<(), String> {
        self.model.initialize(time, &mut self.values, diag)
    }
    fn update_outputs(&mut self, time: f64) {
        self.model.update_outputs(time, &mut self.values);
    }
    fn do_step(&mut self, time: f64, h: f64) -> Result<(), String> {
        self.model.do_step(time, h, &mut self.values)
    }
    fn save_state(&self, w: &mut StateWriter) {
        w.f64s(self.values.as_slice());
        self.model.save_state(w);
    }
    fn load_state(&mut self, r: &mut StateReader) -> Result<(), String> {
        r.f64s_into(self.values.as_mut_slice())?;
        if let Some((i, _)) = self
            .values
            .as_slice()
            .iter()
            .enumerate()
            .find(|(_, x)| !x.is_finite())
        {
            return Err(format!(
                "serialized state holds a non-finite value for {}",
                scalar_name(M::VARIABLES, i).unwrap_or_default()
            ));
        }
        self.model.load_state(r)
    }
    fn clone_box(&self) -> Box<dyn ModelHost> {
        Box::new(self.clone())
    }
    fn assign_from(&mut self, other: &dyn ModelHost) -> bool {
        match other.as_any().downcast_ref::<Self>() {
            Some(o) => {
                self.model.clone_from(&o.model);
                self.values.clone_from(&o.values);
                true
            }
            None => false,
        }
    }
    fn as_any(&self) -> &dyn Any {
        self
    }
}

/// Tag in the first word of every [`Snapshot`], checked before a pointer is used as one.
pub const SNAPSHOT_MAGIC: u64 = 0x5354_4154_4553_4d43;
/// Tag in the first word of every live [`Instance`]; cleared when it is freed.
pub const INSTANCE_MAGIC: u64 = 0x494e_5354_4153_4d43;

/// A saved FMU state (`fmi2FMUstate`): the model and values, the time, and whose it is.
#[repr(C)]
pub struct Snapshot {
    pub(crate) magic: u64,
    guid: String,
    time: f64,
    last_successful_time: f64,
    host: Box<dyn ModelHost>,
}

/// Outcome of a call as seen by the layer: OK, or the reason it failed.
type Outcome<T = ()> = Result<T, String>;

/// Collects model diagnostics during a call, to be logged once the model returns.
#[derive(Default)]
struct Collected {
    messages: Vec<(Status, String)>,
}

impl Diagnostics for Collected {
    fn warning(&mut self, message: &str) {
        self.messages.push((Status::Warning, message.to_string()));
    }
    fn info(&mut self, message: &str) {
        self.messages.push((Status::Ok, message.to_string()));
    }
}

/// One FMU instance.
#[repr(C)]
pub struct Instance {
    pub(crate) magic: u64,
    pub(crate) name: String,
    guid: String,
    state: MachineState,
    logging_on: bool,
    /// Bit i set: category i of [`LOG_CATEGORIES`] enabled.
    categories: u32,
    sink: Box<dyn LogSink>,
    host: Box<dyn ModelHost>,
    /// The model's scalar variables, indexed by value reference.
    variables: Box<[ScalarVariable]>,
    time: f64,
    start_time: f64,
    stop_time: Option<f64>,
    last_successful_time: f64,
    /// Outputs are stale after a set-call.
    dirty: bool,
    /// Whether the current call logged a warning (its status is then fmi2Warning).
    warned: bool,
}

impl Instance {
    pub fn new(
        name: String,
        guid: String,
        host: Box<dyn ModelHost>,
        sink: Box<dyn LogSink>,
        logging_on: bool,
    ) -> Self {
        Self {
            magic: INSTANCE_MAGIC,
            name,
            guid,
            state: MachineState::Instantiated,
            logging_on,
            categories: u32::MAX,
            sink,
            variables: scalar_variables(host.decls()).into_boxed_slice(),
            host,
            time: 0.0,
            start_time: 0.0,
            stop_time: None,
            last_successful_time: 0.0,
            dirty: true,
            warned: false,
        }
    }

    pub fn state(&self) -> MachineState {
        self.state
    }

    pub fn time(&self) -> f64 {
        self.time
    }

    /// Whether messages of `category` reach the logger. Warnings and errors always do, so
    /// that a call returning fmi2Warning or worse is never silent.
    pub fn log_enabled(&self, category: Category) -> bool {
        matches!(
            category,
            Category::Warning | Category::Error | Category::Fatal
        ) || (self.logging_on && self.categories & (1 << category as u32) != 0)
    }

    pub fn log(&self, status: Status, category: Category, message: &str) {
        if self.log_enabled(category) {
            self.sink.log(status, category, message);
        }
    }

    /// Logs a call with its arguments, formatted only when `logCalls` is enabled.
    pub fn log_call(&self, call: Call, args: impl FnOnce() -> String) {
        if self.log_enabled(Category::Calls) {
            self.sink.log(
                Status::Ok,
                Category::Calls,
                &format!("{}({})", call.name(), args()),
            );
        }
    }

    /// Runs `f` if `call` is allowed in the current state; maps its outcome to a status.
    /// Every failure is logged with the function's name and moves the instance into the
    /// error state, as the standard requires after `fmi2Error`.
    pub fn run<T>(
        &mut self,
        call: Call,
        f: impl FnOnce(&mut Self) -> Outcome<T>,
    ) -> Result<T, Status> {
        if call.allowed() & self.state.bit() == 0 {
            let msg = format!(
                "{}: illegal call sequence: not allowed in state {:?}",
                call.name(),
                self.state
            );
            return Err(self.fail(&msg));
        }
        self.warned = false;
        match f(self) {
            Ok(v) => Ok(v),
            Err(reason) => Err(self.fail(&format!("{}: {reason}", call.name()))),
        }
    }

    /// The status of a call that succeeded: `Warning` if it logged a warning.
    pub fn ok_status(&self) -> Status {
        if self.warned {
            Status::Warning
        } else {
            Status::Ok
        }
    }

    fn fail(&mut self, message: &str) -> Status {
        self.log(Status::Error, Category::Error, message);
        self.state = MachineState::Error;
        Status::Error
    }

    /// A panic caught at the C boundary: report it and refuse further work until reset.
    pub fn on_panic(&mut self, call: Call, what: &str) -> Status {
        self.fail(&format!(
            "{}: internal error (panic: {what}); the instance must be reset or freed",
            call.name()
        ))
    }

    // ----- logging control ------------------------------------------------------------

    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> Outcome {
        let mut mask = 0u32;
        for c in categories {
            match LOG_CATEGORIES.iter().position(|(n, _)| n == c) {
                Some(i) if LOG_CATEGORIES[i].0 == "logAll" => mask = u32::MAX,
                Some(i) => mask |= 1 << i,
                None => {
                    let known: Vec<_> = LOG_CATEGORIES.iter().map(|(n, _)| *n).collect();
                    return Err(format!(
                        "unknown log category \"{c}\" (declared: {})",
                        known.join(", ")
                    ));
                }
            }
        }
        self.logging_on = on;
        self.categories = if categories.is_empty() {
            u32::MAX
        } else {
            mask
        };
        Ok(())
    }

    // ----- life cycle -------------------------------------------------------------------

    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Outcome {
        if !start_time.is_finite() {
            return Err(format!("startTime must be finite (got {start_time})"));
        }
        if let Some(tol) = tolerance
            && !(tol.is_finite() && tol > 0.0)
        {
            return Err(format!("tolerance must be positive and finite (got {tol})"));
        }
        if let Some(stop) = stop_time
            && (stop.is_nan() || stop < start_time)
        {
            return Err(format!(
                "stopTime ({stop}) must not be before startTime ({start_time})"
            ));
        }
        self.start_time = start_time;
        self.time = start_time;
        self.last_successful_time = start_time;
        self.stop_time = stop_time;
        self.host.setup_experiment(tolerance, start_time);
        Ok(())
    }

    pub fn enter_initialization_mode(&mut self) -> Outcome {
        self.state = MachineState::InitializationMode;
        self.dirty = true;
        Ok(())
    }

    pub fn exit_initialization_mode(&mut self) -> Outcome {
        let mut diag = Collected::default();
        let result = self.host.initialize(self.time, &mut diag);
        for (status, message) in &diag.messages {
            if *status == Status::Warning {
                self.warned = true;
                self.log(*status, Category::Warning, message);
            } else {
                self.log(*status, Category::Events, message);
            }
        }
        result?;
        self.outputs_at(self.time)?;
        self.dirty = false;
        self.state = MachineState::StepComplete;
        Ok(())
    }

    pub fn terminate(&mut self) -> Outcome {
        self.state = MachineState::Terminated;
        Ok(())
    }

    pub fn reset(&mut self) -> Outcome {
        self.host.reset();
        self.state = MachineState::Instantiated;
        self.time = 0.0;
        self.start_time = 0.0;
        self.stop_time = None;
        self.last_successful_time = 0.0;
        self.dirty = true;
        Ok(())
    }

    // ----- values -----------------------------------------------------------------------

    fn decl(&self, vr: u32) -> Outcome<&ScalarVariable> {
        self.variables
            .get(vr as usize)
            .ok_or_else(|| format!("unknown value reference {vr}"))
    }

    /// Brings the outputs up to date before they are read.
    fn refresh(&mut self) -> Outcome {
        if !self.dirty {
            return Ok(());
        }
        match self.state {
            MachineState::InitializationMode => {
                // Outputs in initialization mode follow the parameters set so far.
                self.host.initialize(self.time, &mut Collected::default())?;
                self.outputs_at(self.time)?;
            }
            MachineState::StepComplete | MachineState::Terminated => self.outputs_at(self.time)?,
            // Elsewhere the values are what the last completed step left.
            _ => {}
        }
        self.dirty = false;
        Ok(())
    }

    /// Reads values of `kind` (checked against each variable's type), passing the i-th to
    /// `write(i, value)`.
    pub fn get(
        &mut self,
        vrs: &[u32],
        kind: GetKind,
        mut write: impl FnMut(usize, f64),
    ) -> Outcome {
        if vrs.is_empty() {
            return Ok(());
        }
        // Check every reference before refreshing, so a bad call costs nothing.
        for &vr in vrs {
            let d = self.decl(vr)?;
            if !kind.matches(d.ty) {
                return Err(format!(
                    "value reference {vr} ({}) is {}, not {}",
                    d.name,
                    type_name(d.ty),
                    kind.name()
                ));
            }
        }
        self.refresh()?;
        let values = self.host.values();
        for (i, &vr) in vrs.iter().enumerate() {
            write(i, values.raw(vr as usize));
        }
        Ok(())
    }

    /// Sets values of `kind`, the i-th being `read(i)`. All values are checked first: on any
    /// error nothing is stored.
    pub fn set(&mut self, vrs: &[u32], kind: GetKind, read: impl Fn(usize) -> f64) -> Outcome {
        let phase = match self.state {
            MachineState::StepComplete => SetPhase::StepComplete,
            _ => SetPhase::BeforeInitExit,
        };
        for (i, &vr) in vrs.iter().enumerate() {
            let d = self.decl(vr)?;
            check_settable(vr, d, read(i), kind, phase)?;
        }
        let values = self.host.values_mut();
        for (i, &vr) in vrs.iter().enumerate() {
            values.set_raw(vr as usize, read(i));
        }
        if !vrs.is_empty() {
            self.dirty = true;
        }
        Ok(())
    }

    /// The reason a String get/set fails: these models have no String variables.
    pub fn no_strings(&self, vrs: &[u32]) -> Outcome {
        match vrs.first() {
            None => Ok(()),
            Some(&vr) => match self.variables.get(vr as usize) {
                Some(d) => Err(format!(
                    "value reference {vr} ({}) is {}, not String",
                    d.name,
                    type_name(d.ty)
                )),
                None => Err(format!(
                    "unknown value reference {vr} (this model has no String variables)"
                )),
            },
        }
    }

    // ----- stepping ---------------------------------------------------------------------

    pub fn do_step(&mut self, t: f64, h: f64) -> Outcome {
        if !(h.is_finite() && h > 0.0) {
            return Err(format!(
                "communicationStepSize must be positive and finite (got {h})"
            ));
        }
        if !t.is_finite() {
            return Err(format!(
                "currentCommunicationPoint must be finite (got {t})"
            ));
        }
        // The importer's time and ours may differ by rounding only.
        let tol = (1e-9 * self.time.abs().max(1.0)).min(1e-3 * h);
        if (t - self.time).abs() > tol {
            return Err(format!(
                "currentCommunicationPoint {t} differs from the time reached, {}",
                self.time
            ));
        }
        let end = t + h;
        if let Some(stop) = self.stop_time
            && end > stop + (1e-9 * stop.abs().max(1.0)).min(1e-3 * h)
        {
            return Err(format!(
                "a step from {t} by {h} ends at {end}, past the stop time {stop}"
            ));
        }
        self.refresh()?;
        if let Err(reason) = self.host.do_step(t, h) {
            return Err(format!("step from t = {t} by h = {h} failed: {reason}"));
        }
        self.time = end;
        self.last_successful_time = end;
        // Outputs at the new time are computed when first read: in a Gauss-Seidel master the
        // next inputs usually arrive before that, and one evaluation then serves both.
        self.dirty = true;
        Ok(())
    }

    /// Recomputes the outputs at `time` and refuses to hand out a non-finite one: whatever a
    /// model does, an importer never reads NaN or infinity from this layer.
    fn outputs_at(&mut self, time: f64) -> Outcome {
        self.host.update_outputs(time);
        let values = self.host.values().as_slice();
        match values.iter().position(|x| !x.is_finite()) {
            None => Ok(()),
            Some(i) => Err(format!(
                "at t = {time}, {} = {} is not finite (parameters out of the model's range?)",
                self.variables[i].name, values[i]
            )),
        }
    }

    pub fn last_successful_time(&self) -> f64 {
        self.last_successful_time
    }

    // ----- FMU state --------------------------------------------------------------------

    pub fn get_fmu_state(&mut self, into: Option<&mut Snapshot>) -> Outcome<Option<Box<Snapshot>>> {
        self.refresh()?;
        match into {
            Some(s) => {
                if s.guid != self.guid || !s.host.assign_from(&*self.host) {
                    return Err("the FMU state given belongs to another model".into());
                }
                s.time = self.time;
                s.last_successful_time = self.last_successful_time;
                Ok(None)
            }
            None => Ok(Some(Box::new(Snapshot {
                magic: SNAPSHOT_MAGIC,
                guid: self.guid.clone(),
                time: self.time,
                last_successful_time: self.last_successful_time,
                host: self.host.clone_box(),
            }))),
        }
    }

    pub fn set_fmu_state(&mut self, s: &Snapshot) -> Outcome {
        if s.guid != self.guid || !self.host.assign_from(&*s.host) {
            return Err("the FMU state given belongs to another model".into());
        }
        self.time = s.time;
        self.last_successful_time = s.last_successful_time;
        self.dirty = false;
        Ok(())
    }

    pub fn serialize(&self, s: &Snapshot) -> Outcome<Vec<u8>> {
        if s.guid != self.guid {
            return Err("the FMU state given belongs to another model".into());
        }
        let mut w = StateWriter::new();
        w.bytes(codec::MAGIC);
        w.u32(codec::FORMAT_VERSION);
        w.u32(self.guid.len() as u32);
        w.bytes(self.guid.as_bytes());
        let mut payload = StateWriter::new();
        payload.f64(s.time);
        payload.f64(s.last_successful_time);
        s.host.save_state(&mut payload);
        let payload = payload.into_bytes();
        w.u64(payload.len() as u64);
        w.bytes(&payload);
        let mut bytes = w.into_bytes();
        let sum = codec::fnv1a64(&bytes);
        bytes.extend_from_slice(&sum.to_le_bytes());
        Ok(bytes)
    }

    /// Decodes bytes written by [`serialize`](Self::serialize), checking every field.
    pub fn deserialize(&self, bytes: &[u8]) -> Outcome<Box<Snapshot>> {
        if bytes.len() < codec::MAGIC.len() + 8 {
            return Err(format!(
                "serialized state is too short ({} bytes)",
                bytes.len()
            ));
        }
        let (body, sum) = bytes.split_at(bytes.len() - 8);
        let mut r = StateReader::new(body);
        if r.take(codec::MAGIC.len())? != codec::MAGIC {
            return Err("these bytes are not a serialized state of this FMU".into());
        }
        let version = r.u32()?;
        if version != codec::FORMAT_VERSION {
            return Err(format!(
                "serialized state has format version {version}; this FMU reads version {}",
                codec::FORMAT_VERSION
            ));
        }
        let guid_len = r.u32()? as usize;
        let guid = r.take(guid_len)?;
        if guid != self.guid.as_bytes() {
            return Err(format!(
                "serialized state belongs to the model with GUID {}, not {}",
                String::from_utf8_lossy(guid),
                self.guid
            ));
        }
        let payload_len = r.u64()?;
        let payload = r.take(usize::try_from(payload_len).map_err(|_| "payload too long")?)?;
        r.finish()?;
        let expected = u64::from_le_bytes(sum.try_into().map_err(|_| "bad checksum field")?);
        if codec::fnv1a64(body) != expected {
            return Err("serialized state is corrupted (checksum mismatch)".into());
        }
        let mut p = StateReader::new(payload);
        let time = p.f64()?;
        let last_successful_time = p.f64()?;
        if !time.is_finite() || !last_successful_time.is_finite() {
            return Err("serialized state holds a non-finite time".into());
        }
        let mut host = self.host.clone_box();
        host.load_state(&mut p)?;
        p.finish()?;
        Ok(Box::new(Snapshot {
            magic: SNAPSHOT_MAGIC,
            guid: self.guid.clone(),
            time,
            last_successful_time,
            host,
        }))
    }

    /// Overwrites `target` with the state decoded from `bytes` (for a non-null `*FMUstate`).
    pub fn deserialize_into(&self, bytes: &[u8], target: &mut Snapshot) -> Outcome {
        let s = self.deserialize(bytes)?;
        *target = *s;
        Ok(())
    }
}

/// Which typed get/set call is used.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GetKind {
    Real,
    Integer,
    Boolean,
}

impl GetKind {
    fn matches(self, ty: VarType) -> bool {
        matches!(
            (self, ty),
            (GetKind::Real, VarType::Real)
                | (GetKind::Integer, VarType::Integer | VarType::Enumeration(_))
                | (GetKind::Boolean, VarType::Boolean)
        )
    }

    fn name(self) -> &'static str {
        match self {
            GetKind::Real => "Real",
            GetKind::Integer => "Integer",
            GetKind::Boolean => "Boolean",
        }
    }
}

fn type_name(ty: VarType) -> &'static str {
    match ty {
        VarType::Real => "Real",
        VarType::Integer => "Integer",
        VarType::Boolean => "Boolean",
        VarType::Enumeration(_) => "an Enumeration",
    }
}

/// Whether `x` may be stored into variable `vr` now, and why not.
fn check_settable(vr: u32, d: &ScalarVariable, x: f64, kind: GetKind, phase: SetPhase) -> Outcome {
    if !kind.matches(d.ty) {
        return Err(format!(
            "value reference {vr} ({}) is {}, not {}",
            d.name,
            type_name(d.ty),
            kind.name()
        ));
    }
    if !d.settable_in(phase) {
        let why = match (d.causality, phase) {
            (Causality::Output | Causality::Local, _) => "it is an output".to_string(),
            (_, SetPhase::StepComplete) => format!(
                "it is a {:?} {:?}, which can only be set before initialization is exited",
                d.variability, d.causality
            )
            .to_lowercase(),
            _ => "its variability forbids it".to_string(),
        };
        return Err(format!(
            "cannot set value reference {vr} ({}): {why}",
            d.name
        ));
    }
    if !x.is_finite() {
        return Err(format!(
            "value {x} for value reference {vr} ({}) is not finite; the value is unchanged",
            d.name
        ));
    }
    if let VarType::Enumeration(e) = d.ty
        && (x < 1.0 || x > e.items.len() as f64)
    {
        let items: Vec<_> = e
            .items
            .iter()
            .enumerate()
            .map(|(i, (n, _))| format!("{} = {n}", i + 1))
            .collect();
        return Err(format!(
            "value {x} for {} is not an item of {} ({})",
            d.name,
            e.name,
            items.join(", ")
        ));
    }
    if d.min.is_some_and(|m| x < m) || d.max.is_some_and(|m| x > m) {
        return Err(format!(
            "value {x} for {} is outside [{}, {}]",
            d.name,
            d.min.map_or("-inf".into(), |m| m.to_string()),
            d.max.map_or("inf".into(), |m| m.to_string())
        ));
    }
    Ok(())
}
