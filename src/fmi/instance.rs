//! One FMU instance: the calls of a face (FMI 2.0 or FMI 3.0 Co-Simulation) on the safe side of
//! the C ABI, each run under the face's state machine, with argument checks and the dispatch
//! to a model. The C ABIs in [`super::v2::ffi`] and [`super::v3::ffi`] only convert pointers into the
//! slices and strings used here.
//!
//! What the faces share is written once, here: logging, the life cycle, the values and their
//! refresh, stepping and saved states. A [`Face`] adds its state machine and the data its own
//! calls keep ([`super::v2::machine::Fmi2`], [`super::v3::Fmi3`]).

use std::fmt::Debug;

use super::access::{ValueType, check_settable, check_type, type_name};
use super::capabilities::{CAPABILITIES, unsupported};
use super::codec::{StateReader, StateWriter};
use super::host::ModelHost;
use super::logging::{Category, Collected, LOG_CATEGORIES, LogSink, MessageBuffer};
use super::model::{Causality, Element, Product, SetPhase, VarType, Variability};
use super::snapshot::{self, Snapshot};
use super::status::Status;
use super::v2::{self, Fmi2};

/// Tag in the first word of every live FMI 2 [`Instance`]; cleared when it is freed.
pub const INSTANCE_MAGIC: u64 = 0x494e_5354_4153_4d43;

/// Outcome of a call as seen by the layer: OK, or the reason it failed.
pub(super) type Outcome<T = ()> = Result<T, String>;

fn can_get_and_set_state() -> Outcome {
    match CAPABILITIES.can_get_and_set_fmu_state {
        true => Ok(()),
        false => Err(unsupported("canGetAndSetFMUstate", false)),
    }
}

fn can_serialize_state() -> Outcome {
    match CAPABILITIES.can_serialize_fmu_state {
        true => Ok(()),
        false => Err(unsupported("canSerializeFMUstate", false)),
    }
}

/// Where a state lies in the life of an instance, as far as the shared calls care.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// Before initialization: the values are the start values and those set.
    Instantiated,
    /// Initialization mode: outputs follow the parameters set so far.
    Initialization,
    /// Between communication steps (and, in FMI 3, in event mode).
    Simulation,
    Terminated,
    /// After a failed call: the values stay as the failure left them.
    Failed,
}

/// One FMI version's face of the layer: its state machine and what its calls keep beside the
/// shared instance.
pub trait Face: Sized + 'static {
    type State: Copy + Debug + PartialEq + Send + 'static;
    type Call: Copy + Debug;
    /// Per-instance data of the face's own calls.
    type Data: Send;
    /// What a saved FMU state keeps of that data (and of the state machine).
    type Saved: Clone + Send;
    /// Tag in the first word of a live instance of this face (faces differ, so that an
    /// instance of one is refused by the functions of the other).
    const INSTANCE_MAGIC: u64;
    /// Tag in the first word of a saved FMU state of this face.
    const SNAPSHOT_MAGIC: u64;
    const INITIAL: Self::State;
    /// Where a failed call leaves the instance.
    const FAILED: Self::State;
    fn call_name(call: Self::Call) -> &'static str;
    /// Whether `call` may be made in `state` (every call asks: a lookup).
    fn allowed(call: Self::Call, state: Self::State) -> bool;
    /// Why `call` may not be made in `state` (asked only when it may not).
    fn refusal(call: Self::Call, state: Self::State) -> String;
    /// Why `call` is not a function of `interface` (a Co-Simulation function called on a
    /// Model Exchange instance, or the reverse), if it is not.
    fn interface_refusal(_call: Self::Call, _interface: Interface) -> Option<&'static str> {
        None
    }
    fn phase(state: Self::State) -> Phase;
    /// The data as at instantiation (for a reset).
    fn reset(data: &mut Self::Data);
    fn save(data: &Self::Data, state: Self::State) -> Self::Saved;
    /// Why `saved` cannot be restored into an instance with `data`, if it cannot.
    fn admits(_data: &Self::Data, _saved: &Self::Saved) -> Outcome {
        Ok(())
    }
    /// Puts `saved` back into `data`; returns the state the instance is then in.
    fn restore(data: &mut Self::Data, saved: &Self::Saved, current: Self::State) -> Self::State;
    /// Written after the GUID as the owner of a serialized state (see [`snapshot::Owner`]),
    /// so that a state serialized by one face is refused by the other.
    const OWNER_TAG: &'static str;
    fn write_saved(saved: &Self::Saved, w: &mut StateWriter);
    fn read_saved(r: &mut StateReader) -> Outcome<Self::Saved>;
}

/// Which interface an instance was instantiated for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interface {
    CoSimulation,
    ModelExchange,
}

/// A model's continuous states as the layer sees them (from its derivative declarations),
/// and the scratch its Model Exchange calls use, allocated once at instantiation.
pub(super) struct Continuous {
    /// Value reference of each state, in the order of the state vector.
    pub(super) states: Box<[u32]>,
    /// Value reference of each state's derivative, same order.
    pub(super) derivatives: Box<[u32]>,
    /// The derivatives of the last evaluation.
    scratch: Box<[f64]>,
    /// Whether the derivative variables' values are older than the state, time or inputs.
    pub(super) stale: bool,
}

impl Continuous {
    fn of(variables: &[Element]) -> Self {
        let mut states = Vec::new();
        let mut derivatives = Vec::new();
        for (vr, e) in variables.iter().enumerate() {
            if let Some(d) = e.decl.derivative {
                states.push((d.of + e.k) as u32);
                derivatives.push(vr as u32);
            }
        }
        Self {
            scratch: vec![0.0; states.len()].into_boxed_slice(),
            states: states.into_boxed_slice(),
            derivatives: derivatives.into_boxed_slice(),
            stale: true,
        }
    }

    pub(super) fn count(&self) -> usize {
        self.states.len()
    }
}

/// What `fmi2NewDiscreteStates` (and `fmi3UpdateDiscreteStates`) report: these models have no
/// discrete states and no events, so nothing ever changes at an event.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EventInfo {
    pub new_discrete_states_needed: bool,
    pub terminate_simulation: bool,
    pub nominals_of_continuous_states_changed: bool,
    pub values_of_continuous_states_changed: bool,
    /// The next time event, if any.
    pub next_event_time: Option<f64>,
}

/// One FMU instance of face `F`.
#[repr(C)]
pub struct Instance<F: Face = Fmi2> {
    pub(crate) magic: u64,
    pub(crate) name: String,
    pub(super) guid: String,
    pub(super) state: F::State,
    logging_on: bool,
    /// Bit i set: category i of [`LOG_CATEGORIES`] enabled.
    categories: u32,
    sink: Box<dyn LogSink>,
    pub(super) host: Box<dyn ModelHost>,
    /// The model's scalar variables, indexed by FMI 2 value reference (value index).
    pub(super) variables: Box<[Element]>,
    pub(super) time: f64,
    pub(super) start_time: f64,
    stop_time: Option<f64>,
    last_successful_time: f64,
    /// Outputs are stale after a set-call.
    pub(super) dirty: bool,
    pub(super) face: F::Data,
    /// What a step's model finding is written into (see [`ModelHost::step_warning`]).
    step_message: MessageBuffer,
    pub(super) interface: Interface,
    pub(super) continuous: Continuous,
}

impl<F: Face> Instance<F> {
    pub fn new(
        name: String,
        guid: String,
        host: Box<dyn ModelHost>,
        sink: Box<dyn LogSink>,
        logging_on: bool,
        face: F::Data,
    ) -> Self {
        Self::with_interface(
            name,
            guid,
            host,
            sink,
            logging_on,
            face,
            Interface::CoSimulation,
        )
    }

    /// An instance for `interface`; the caller has checked that a Model Exchange instance's
    /// model has continuous states ([`has_continuous_states`]).
    pub fn with_interface(
        name: String,
        guid: String,
        host: Box<dyn ModelHost>,
        sink: Box<dyn LogSink>,
        logging_on: bool,
        face: F::Data,
        interface: Interface,
    ) -> Self {
        let variables = Element::all(host.decls());
        Self {
            continuous: Continuous::of(&variables),
            interface,
            magic: F::INSTANCE_MAGIC,
            name,
            guid,
            state: F::INITIAL,
            logging_on,
            categories: u32::MAX,
            sink,
            variables,
            host,
            time: 0.0,
            start_time: 0.0,
            stop_time: None,
            last_successful_time: 0.0,
            dirty: true,
            face,
            step_message: MessageBuffer::new(),
        }
    }

    pub fn state(&self) -> F::State {
        self.state
    }

    pub fn time(&self) -> f64 {
        self.time
    }

    /// Whether messages of `category` reach the logger. Warnings and errors always do, so
    /// that neither a finding nor a failure is ever silent.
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
    pub fn log_call(&self, call: F::Call, args: impl FnOnce() -> String) {
        if self.log_enabled(Category::Calls) {
            self.sink.log(
                Status::Ok,
                Category::Calls,
                &format!("{}({})", F::call_name(call), args()),
            );
        }
    }

    /// Runs `f` if `call` is allowed in the current state; maps its outcome to a status.
    /// Every failure is logged with the function's name and moves the instance into the
    /// face's failed state, as the standard requires after an error.
    pub fn run<T>(
        &mut self,
        call: F::Call,
        f: impl FnOnce(&mut Self) -> Outcome<T>,
    ) -> Result<T, Status> {
        // The other interface's calls first: that is the reason, whatever the state.
        if let Some(why) = F::interface_refusal(call, self.interface) {
            let msg = format!("{}: illegal call sequence: {why}", F::call_name(call));
            return Err(self.fail(&msg));
        }
        if !F::allowed(call, self.state) {
            let msg = format!("{}: {}", F::call_name(call), F::refusal(call, self.state));
            return Err(self.fail(&msg));
        }
        match f(self) {
            Ok(v) => Ok(v),
            Err(reason) => Err(self.fail(&format!("{}: {reason}", F::call_name(call)))),
        }
    }

    /// The status of a call that succeeded. A warning it logged (a finding such as the
    /// controller's gain condition) does not make it a warning status: the call did its job,
    /// and strict importers treat anything but OK from initialization as a failure.
    pub fn ok_status(&self) -> Status {
        Status::Ok
    }

    fn fail(&mut self, message: &str) -> Status {
        self.log(Status::Error, Category::Error, message);
        self.state = F::FAILED;
        Status::Error
    }

    /// A panic caught at the C boundary: report it and refuse further work until reset.
    pub fn on_panic(&mut self, call: F::Call, what: &str) -> Status {
        self.fail(&format!(
            "{}: internal error (panic: {what}); the instance must be reset or freed",
            F::call_name(call)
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

    /// Into initialization mode (state `to`).
    pub(super) fn enter_initialization(&mut self, to: F::State) {
        self.state = to;
        self.dirty = true;
    }

    /// Initializes the model with the values set and computes the outputs, then moves to `to`.
    pub(super) fn exit_initialization(&mut self, to: F::State) -> Outcome {
        let mut diag = Collected::default();
        let mut result = self.host.initialize(self.time, &mut diag);
        if result.is_ok() && self.interface == Interface::ModelExchange {
            result = self.host.enter_model_exchange(self.time, &mut diag);
        }
        for (status, message) in &diag.messages {
            if *status == Status::Warning {
                self.log(*status, Category::Warning, message);
            } else {
                self.log(*status, Category::Events, message);
            }
        }
        result?;
        self.outputs_at(self.time)?;
        self.dirty = false;
        self.state = to;
        Ok(())
    }

    pub(super) fn terminate_into(&mut self, to: F::State) -> Outcome {
        self.state = to;
        Ok(())
    }

    pub fn reset(&mut self) -> Outcome {
        self.host.reset();
        F::reset(&mut self.face);
        self.state = F::INITIAL;
        self.time = 0.0;
        self.start_time = 0.0;
        self.stop_time = None;
        self.last_successful_time = 0.0;
        self.dirty = true;
        self.continuous.stale = true;
        Ok(())
    }

    // ----- values -----------------------------------------------------------------------

    pub(super) fn decl(&self, vr: u32) -> Outcome<&Element> {
        self.variables
            .get(vr as usize)
            .ok_or_else(|| format!("unknown value reference {vr}"))
    }

    /// When a set-call happens, as far as settability is concerned.
    pub(super) fn set_phase(&self) -> SetPhase {
        match F::phase(self.state) {
            Phase::Simulation => SetPhase::StepComplete,
            _ => SetPhase::BeforeInitExit,
        }
    }

    /// Brings the outputs up to date before they are read.
    pub(super) fn refresh(&mut self) -> Outcome {
        if !self.dirty {
            return Ok(());
        }
        match F::phase(self.state) {
            Phase::Initialization => {
                // Outputs in initialization mode follow the parameters set so far.
                self.host.initialize(self.time, &mut Collected::default())?;
                self.outputs_at(self.time)?;
            }
            Phase::Simulation | Phase::Terminated => self.outputs_at(self.time)?,
            // Elsewhere the values are what the last completed step left.
            Phase::Instantiated | Phase::Failed => {}
        }
        self.dirty = false;
        self.continuous.stale = true;
        Ok(())
    }

    /// Brings the derivative variables up to date, if `vrs` reads one (they cost an
    /// evaluation of the model's dynamics, which a read of the other outputs does not).
    pub(super) fn refresh_derivatives(&mut self, vrs: &[u32]) -> Outcome {
        if !self.continuous.stale
            || self.continuous.count() == 0
            || !vrs
                .iter()
                .any(|&vr| self.variables[vr as usize].decl.derivative.is_some())
            || !matches!(
                F::phase(self.state),
                Phase::Initialization | Phase::Simulation | Phase::Terminated
            )
        {
            return Ok(());
        }
        self.evaluate_derivatives()?;
        let c = &self.continuous;
        let values = self.host.values_mut();
        for (i, &vr) in c.derivatives.iter().enumerate() {
            values.set_raw(vr as usize, c.scratch[i]);
        }
        Ok(())
    }

    /// The model's derivatives at the current time, state and inputs, into the scratch;
    /// a non-finite one is an error.
    fn evaluate_derivatives(&mut self) -> Outcome {
        let time = self.time;
        self.host.derivatives(time, &mut self.continuous.scratch)?;
        if let Some(i) = self.continuous.scratch.iter().position(|x| !x.is_finite()) {
            return Err(format!(
                "at t = {time}, {} = {} is not finite",
                self.variables[self.continuous.derivatives[i] as usize].name(),
                self.continuous.scratch[i]
            ));
        }
        self.continuous.stale = false;
        Ok(())
    }

    /// Reads values of `kind` (checked against each variable's type), passing the i-th to
    /// `write(i, value)`.
    pub fn get(
        &mut self,
        vrs: &[u32],
        kind: ValueType,
        mut write: impl FnMut(usize, f64),
    ) -> Outcome {
        if vrs.is_empty() {
            return Ok(());
        }
        // Check every reference before refreshing, so a bad call costs nothing.
        for &vr in vrs {
            check_type(vr, self.decl(vr)?, kind)?;
        }
        self.refresh()?;
        self.refresh_derivatives(vrs)?;
        let values = self.host.values();
        for (i, &vr) in vrs.iter().enumerate() {
            write(i, values.raw(vr as usize));
        }
        Ok(())
    }

    /// Sets values of `kind`, the i-th being `read(i)`. All values are checked first: on any
    /// error nothing is stored.
    pub fn set(&mut self, vrs: &[u32], kind: ValueType, read: impl Fn(usize) -> f64) -> Outcome {
        let phase = self.set_phase();
        for (i, &vr) in vrs.iter().enumerate() {
            let d = self.decl(vr)?;
            let x = read(i);
            // The common case (an input or tunable Real) in one test of a precomputed flag;
            // anything else takes the full checks, which give the reason.
            if kind == ValueType::Real && d.takes_any_finite_real(phase) && x.is_finite() {
                continue;
            }
            check_settable(vr, d, x, kind, phase)?;
        }
        let values = self.host.values_mut();
        for (i, &vr) in vrs.iter().enumerate() {
            values.set_raw(vr as usize, read(i));
        }
        if !vrs.is_empty() {
            self.dirty = true;
            self.continuous.stale = true;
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
                    d.name(),
                    type_name(d.decl.ty)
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
        self.log_step_warning();
        self.time = end;
        self.last_successful_time = end;
        // Outputs at the new time are computed when first read: in a Gauss-Seidel master the
        // next inputs usually arrive before that, and one evaluation then serves both.
        self.dirty = true;
        Ok(())
    }

    /// Recomputes the outputs at `time` and refuses to hand out a non-finite one: whatever a
    /// model does, an importer never reads NaN or infinity from this layer.
    pub(super) fn outputs_at(&mut self, time: f64) -> Outcome {
        self.host.update_outputs(time);
        let values = self.host.values().as_slice();
        if all_finite(values) {
            return Ok(());
        }
        // Under Model Exchange the state is the importer's: a non-finite output from finite
        // states is most often its integrator's divergence.
        let hint = match self.interface {
            Interface::CoSimulation => "parameters out of the model's range?",
            Interface::ModelExchange => {
                "the continuous states set by the importer out of the model's range: has its \
                 integrator diverged? A smaller step or a variable-step solver may help"
            }
        };
        match values.iter().position(|x| !x.is_finite()) {
            None => Ok(()),
            Some(i) => Err(format!(
                "at t = {time}, {} = {} is not finite ({hint})",
                self.variables[i].name(),
                values[i]
            )),
        }
    }

    pub fn last_successful_time(&self) -> f64 {
        self.last_successful_time
    }

    // ----- Model Exchange ---------------------------------------------------------------

    pub fn interface(&self) -> Interface {
        self.interface
    }

    /// Number of continuous states of the model (0: Co-Simulation only).
    pub fn state_count(&self) -> usize {
        self.continuous.count()
    }

    fn model_exchange(&self) -> Outcome {
        match self.interface {
            Interface::ModelExchange => Ok(()),
            Interface::CoSimulation => Err(
                "this instance was instantiated for Co-Simulation; the Model Exchange functions need a Model Exchange instance"
                    .into(),
            ),
        }
    }

    /// Checks an importer's count `n` (named `what`) against the number of states.
    fn state_vector(&self, n: usize, what: &str) -> Outcome {
        self.model_exchange()?;
        match n == self.continuous.count() {
            true => Ok(()),
            false => Err(format!(
                "{what} = {n}, but the model has {} continuous states",
                self.continuous.count()
            )),
        }
    }

    pub fn set_time(&mut self, time: f64) -> Outcome {
        self.model_exchange()?;
        if !time.is_finite() {
            return Err(format!("time must be finite (got {time})"));
        }
        self.time = time;
        self.dirty = true;
        self.continuous.stale = true;
        Ok(())
    }

    /// Sets the state vector; a non-finite value is refused, naming its state, and nothing
    /// is stored.
    pub fn set_continuous_states(&mut self, x: &[f64], what: &str) -> Outcome {
        self.state_vector(x.len(), what)?;
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            return Err(format!(
                "x[{i}] = {} (the state {}) is not finite",
                x[i],
                self.variables[self.continuous.states[i] as usize].name()
            ));
        }
        self.host.set_continuous_states(x)?;
        self.dirty = true;
        self.continuous.stale = true;
        Ok(())
    }

    pub fn get_continuous_states(&mut self, x: &mut [f64], what: &str) -> Outcome {
        self.state_vector(x.len(), what)?;
        self.initialized_for_me()?;
        self.host.continuous_states(x);
        Ok(())
    }

    /// The state derivatives at the current time, state and inputs. Nothing else is
    /// computed (the outputs wait for a read), so that an integrator's calls cost one
    /// evaluation of the dynamics.
    pub fn get_derivatives(&mut self, dx: &mut [f64], what: &str) -> Outcome {
        self.state_vector(dx.len(), what)?;
        self.initialized_for_me()?;
        if self.continuous.stale {
            self.evaluate_derivatives()?;
        }
        dx.copy_from_slice(&self.continuous.scratch);
        Ok(())
    }

    /// In initialization mode the model follows the parameters set so far: it is built
    /// before a state or derivative is read (elsewhere it exists, or the call is refused).
    fn initialized_for_me(&mut self) -> Outcome {
        if F::phase(self.state) == Phase::Initialization {
            self.refresh()?;
        }
        Ok(())
    }

    pub fn get_nominals(&mut self, x: &mut [f64], what: &str) -> Outcome {
        self.state_vector(x.len(), what)?;
        // Angles and velocities of order one: the states' nominal values are all 1.
        x.fill(1.0);
        Ok(())
    }

    pub fn get_event_indicators(&mut self, n: usize, what: &str) -> Outcome {
        self.model_exchange()?;
        match n {
            0 => Ok(()),
            _ => Err(format!(
                "{what} = {n}, but the model has no event indicators (numberOfEventIndicators = 0)"
            )),
        }
    }

    /// What an event changes: nothing (no discrete states, no time or state events).
    pub fn new_discrete_states(&mut self) -> Outcome<EventInfo> {
        self.model_exchange()?;
        Ok(EventInfo {
            new_discrete_states_needed: false,
            terminate_simulation: false,
            nominals_of_continuous_states_changed: false,
            values_of_continuous_states_changed: false,
            next_event_time: None,
        })
    }

    /// An accepted integrator step: the model counts what it counts there (stop contacts);
    /// no event is ever requested.
    pub fn completed_integrator_step(&mut self) -> Outcome {
        self.model_exchange()?;
        self.host.completed_integrator_step(self.time);
        self.log_step_warning();
        self.last_successful_time = self.time;
        self.dirty = true;
        Ok(())
    }

    /// Logs what the model found in the step just taken (a Co-Simulation step or an
    /// importer's accepted integrator step), if anything, as a warning.
    fn log_step_warning(&mut self) {
        self.step_message.clear();
        if self.host.step_warning(&mut self.step_message) {
            self.log(
                Status::Warning,
                Category::Warning,
                self.step_message.as_str(),
            );
        }
    }

    /// `out = J seed` ([`Product::Directional`]) or `Jᵀ seed` ([`Product::Adjoint`]) for
    /// `J = ∂unknowns/∂knowns`: the knowns are states or continuous Real inputs, the
    /// unknowns state derivatives or continuous Real outputs; anything else is refused with
    /// the variable's name.
    pub fn jacobian_product(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
        out: &mut [f64],
        product: Product,
    ) -> Outcome {
        if self.continuous.count() == 0 {
            return Err(unsupported("providesDirectionalDerivative", false));
        }
        let continuous_real = |e: &Element, c: Causality| {
            e.decl.causality == c
                && e.decl.ty == VarType::Real
                && e.decl.variability == Variability::Continuous
        };
        for &vr in knowns {
            let e = self.decl(vr)?;
            if !(self.continuous.states.contains(&vr) || continuous_real(e, Causality::Input)) {
                return Err(format!(
                    "known value reference {vr} ({}) is not a continuous state or a continuous Real input",
                    e.name()
                ));
            }
        }
        for &vr in unknowns {
            let e = self.decl(vr)?;
            if !(e.decl.derivative.is_some() || continuous_real(e, Causality::Output)) {
                return Err(format!(
                    "unknown value reference {vr} ({}) is not a state derivative or a continuous Real output",
                    e.name()
                ));
            }
        }
        if let Some(i) = seed.iter().position(|v| !v.is_finite()) {
            return Err(format!("the seed's value {i} = {} is not finite", seed[i]));
        }
        self.initialized_for_me()?;
        let time = self.time;
        self.host
            .jacobian_product(time, unknowns, knowns, seed, out, product)
    }

    // ----- FMU state --------------------------------------------------------------------

    pub fn get_fmu_state(
        &mut self,
        into: Option<&mut Snapshot<F>>,
    ) -> Outcome<Option<Box<Snapshot<F>>>> {
        can_get_and_set_state()?;
        self.refresh()?;
        let face = F::save(&self.face, self.state);
        match into {
            Some(s) => {
                if s.guid != self.guid || !s.host.assign_from(&*self.host) {
                    return Err("the FMU state given belongs to another model".into());
                }
                s.time = self.time;
                s.last_successful_time = self.last_successful_time;
                s.face = face;
                Ok(None)
            }
            None => Ok(Some(Box::new(Snapshot {
                magic: F::SNAPSHOT_MAGIC,
                guid: self.guid.clone(),
                time: self.time,
                last_successful_time: self.last_successful_time,
                host: self.host.clone_box(),
                face,
            }))),
        }
    }

    pub fn set_fmu_state(&mut self, s: &Snapshot<F>) -> Outcome {
        can_get_and_set_state()?;
        F::admits(&self.face, &s.face)?;
        if s.guid != self.guid || !self.host.assign_from(&*s.host) {
            return Err("the FMU state given belongs to another model".into());
        }
        self.time = s.time;
        self.last_successful_time = s.last_successful_time;
        self.state = F::restore(&mut self.face, &s.face, self.state);
        self.dirty = false;
        self.continuous.stale = true;
        Ok(())
    }

    pub fn serialize(&self, s: &Snapshot<F>) -> Outcome<Vec<u8>> {
        let payload_len = self.payload_len(s)?;
        Ok(snapshot::frame_with(self.owner(), payload_len, |w| {
            Self::write_payload(s, w)
        }))
    }

    /// The length of [`serialize`](Self::serialize)'s bytes, counted without writing them
    /// (`fmi2SerializedFMUstateSize` allocates nothing).
    pub fn serialized_len(&self, s: &Snapshot<F>) -> Outcome<usize> {
        let payload_len = self.payload_len(s)?;
        Ok(snapshot::framed_len(self.owner(), payload_len))
    }

    fn owner(&self) -> snapshot::Owner<'_> {
        snapshot::Owner {
            guid: &self.guid,
            tag: F::OWNER_TAG,
        }
    }

    fn payload_len(&self, s: &Snapshot<F>) -> Outcome<usize> {
        can_serialize_state()?;
        if s.guid != self.guid {
            return Err("the FMU state given belongs to another model".into());
        }
        let mut counter = StateWriter::counter();
        Self::write_payload(s, &mut counter);
        Ok(counter.len())
    }

    fn write_payload(s: &Snapshot<F>, w: &mut StateWriter) {
        w.f64(s.time);
        w.f64(s.last_successful_time);
        s.host.save_state(w);
        F::write_saved(&s.face, w);
    }

    /// Decodes bytes written by [`serialize`](Self::serialize), checking every field.
    pub fn deserialize(&self, bytes: &[u8]) -> Outcome<Box<Snapshot<F>>> {
        can_serialize_state()?;
        let payload = snapshot::unframe(self.owner(), bytes)?;
        let mut p = StateReader::new(payload);
        let time = p.f64()?;
        let last_successful_time = p.f64()?;
        if !time.is_finite() || !last_successful_time.is_finite() {
            return Err("serialized state holds a non-finite time".into());
        }
        let mut host = self.host.clone_box();
        host.load_state(&mut p)?;
        let face = F::read_saved(&mut p)?;
        p.finish()?;
        Ok(Box::new(Snapshot {
            magic: F::SNAPSHOT_MAGIC,
            guid: self.guid.clone(),
            time,
            last_successful_time,
            host,
            face,
        }))
    }

    /// Overwrites `target` with the state decoded from `bytes` (for a non-null `*FMUstate`).
    pub fn deserialize_into(&self, bytes: &[u8], target: &mut Snapshot<F>) -> Outcome {
        let s = self.deserialize(bytes)?;
        *target = *s;
        Ok(())
    }
}

/// Whether a model can be instantiated for Model Exchange: it declares state derivatives.
pub fn has_continuous_states(host: &dyn ModelHost) -> bool {
    host.decls().iter().any(|d| d.derivative.is_some())
}

/// The FMI 2.0 life cycle (the calls whose states are FMI 2's).
impl Instance<Fmi2> {
    pub fn enter_initialization_mode(&mut self) -> Outcome {
        self.enter_initialization(v2::State::InitializationMode);
        Ok(())
    }

    /// Into step complete (Co-Simulation) or event mode (Model Exchange).
    pub fn exit_initialization_mode(&mut self) -> Outcome {
        match self.interface {
            Interface::CoSimulation => self.exit_initialization(v2::State::StepComplete),
            Interface::ModelExchange => self.exit_initialization(v2::State::EventMode),
        }
    }

    pub fn enter_event_mode(&mut self) -> Outcome {
        self.model_exchange()?;
        self.state = v2::State::EventMode;
        Ok(())
    }

    pub fn enter_continuous_time_mode(&mut self) -> Outcome {
        self.model_exchange()?;
        self.state = v2::State::ContinuousTimeMode;
        Ok(())
    }

    pub fn terminate(&mut self) -> Outcome {
        self.terminate_into(v2::State::Terminated)
    }
}

/// Whether every value is finite, without an early exit so that it vectorizes: `0 x` is ±0
/// for a finite `x` and NaN for NaN or ±∞, and NaN survives any sum. Eight running sums (a
/// fixed order of additions, so LLVM may keep them in vector registers); the state of every
/// variable is scanned once per step, 300 values for a 7-joint controller.
fn all_finite(values: &[f64]) -> bool {
    let mut acc = [0.0f64; 8];
    let chunks = values.chunks_exact(8);
    let rest = chunks.remainder();
    for c in chunks {
        for (a, x) in acc.iter_mut().zip(c) {
            *a += x * 0.0;
        }
    }
    let tail: f64 = rest.iter().map(|x| x * 0.0).sum();
    (acc.iter().sum::<f64>() + tail) == 0.0
}

#[cfg(test)]
mod tests {
    #[test]
    fn all_finite_sees_every_non_finite_value_wherever_it_is() {
        for len in [0, 1, 7, 8, 9, 300, 301] {
            let v: Vec<f64> = (0..len).map(|i| (i as f64 - 100.0) * 1e300).collect();
            assert!(super::all_finite(&v), "{len}");
            for i in 0..len {
                for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                    let mut w = v.clone();
                    w[i] = bad;
                    assert!(!super::all_finite(&w), "{len} {i} {bad}");
                }
            }
        }
    }

    use std::cell::RefCell;
    use std::rc::Rc;

    use super::*;
    use crate::fmi::codec::{StateReader, StateWriter};
    use crate::fmi::host::Host;
    use crate::fmi::model::{Diagnostics, FmuModel, ModelResult, VarDecl};
    use crate::fmi::v2::machine::Call;
    use crate::fmi::values::Values;

    crate::declare_variables! {
        struct Var: VARIABLES {
            U => dimensionless_input("u", 0.0, "Input"),
            Y => dimensionless_output("y", "Twice the input").feedthrough(),
            Gain => dimensionless_parameter("gain", 2.0, "Factor").tunable(),
        }
    }

    /// y = gain u; a step fails when u is negative.
    #[derive(Clone)]
    struct Doubler;

    impl FmuModel for Doubler {
        const IDENTIFIER: &'static str = "Doubler";
        const DESCRIPTION: &'static str = "y = gain u";
        const DOCUMENTATION: &'static str = "";
        const VARIABLES: &'static [VarDecl] = VARIABLES;
        fn new(_: &Values) -> Self {
            Doubler
        }
        fn initialize(&mut self, _: f64, _: &mut Values, d: &mut dyn Diagnostics) -> ModelResult {
            d.info("initialized");
            Ok(())
        }
        fn update_outputs(&mut self, _: f64, v: &mut Values) {
            v.set(Var::Y, v.get(Var::Gain) * v.get(Var::U));
        }
        fn do_step(&mut self, _: f64, _: f64, v: &mut Values) -> ModelResult {
            match v.get(Var::U) < 0.0 {
                true => Err("u is negative".into()),
                false => Ok(()),
            }
        }
        fn save_state(&self, _: &mut StateWriter) {}
        fn load_state(&mut self, _: &mut StateReader) -> ModelResult {
            Ok(())
        }
    }

    #[derive(Clone, Default)]
    struct Log(Rc<RefCell<Vec<(Status, String)>>>);

    impl LogSink for Log {
        fn log(&self, status: Status, _: Category, message: &str) {
            self.0.borrow_mut().push((status, message.to_string()));
        }
    }

    fn instance() -> (Instance, Log) {
        let log = Log::default();
        let inst = Instance::<Fmi2>::new(
            "test".into(),
            "{guid}".into(),
            Box::new(Host::<Doubler>::new()),
            Box::new(log.clone()),
            false,
            (),
        );
        (inst, log)
    }

    fn initialized() -> (Instance, Log) {
        let (mut i, log) = instance();
        i.run(Call::SetupExperiment, |i| {
            i.setup_experiment(None, 0.0, None)
        })
        .unwrap();
        i.run(Call::EnterInitializationMode, |i| {
            i.enter_initialization_mode()
        })
        .unwrap();
        i.run(Call::ExitInitializationMode, |i| {
            i.exit_initialization_mode()
        })
        .unwrap();
        (i, log)
    }

    #[test]
    fn the_life_cycle_walks_the_standards_states() {
        let (mut i, _) = instance();
        assert_eq!(i.state(), v2::State::Instantiated);
        i.run(Call::EnterInitializationMode, |i| {
            i.enter_initialization_mode()
        })
        .unwrap();
        assert_eq!(i.state(), v2::State::InitializationMode);
        i.run(Call::ExitInitializationMode, |i| {
            i.exit_initialization_mode()
        })
        .unwrap();
        assert_eq!(i.state(), v2::State::StepComplete);
        i.run(Call::DoStep, |i| i.do_step(0.0, 0.5)).unwrap();
        assert_eq!((i.state(), i.time()), (v2::State::StepComplete, 0.5));
        i.run(Call::Terminate, |i| i.terminate()).unwrap();
        assert_eq!(i.state(), v2::State::Terminated);
        i.run(Call::Reset, |i| i.reset()).unwrap();
        assert_eq!((i.state(), i.time()), (v2::State::Instantiated, 0.0));
    }

    #[test]
    fn a_call_in_a_state_that_forbids_it_is_an_error_that_runs_nothing() {
        for call in Call::ALL {
            for state in [
                v2::State::Instantiated,
                v2::State::InitializationMode,
                v2::State::StepComplete,
                v2::State::StepFailed,
                v2::State::Terminated,
                v2::State::Error,
                v2::State::Fatal,
            ] {
                let (mut i, log) = instance();
                i.state = state;
                let mut ran = false;
                let r = i.run(call, |_| {
                    ran = true;
                    Ok(())
                });
                // A Model Exchange call on this Co-Simulation instance is refused anywhere.
                let allowed = call.allowed_in(state)
                    && Fmi2::interface_refusal(call, Interface::CoSimulation).is_none();
                assert_eq!(r.is_ok(), allowed, "{call:?} in {state:?}");
                assert_eq!(ran, r.is_ok());
                if r.is_err() {
                    assert_eq!(r, Err(Status::Error));
                    assert_eq!(i.state(), v2::State::Error);
                    let log = log.0.borrow();
                    let (status, message) = log.last().unwrap();
                    assert_eq!(*status, Status::Error);
                    assert!(
                        message.starts_with(call.name())
                            && message.contains("illegal call sequence"),
                        "{message}"
                    );
                } else {
                    assert_eq!(i.state(), state, "a run alone changes no state");
                }
            }
        }
    }

    #[test]
    fn a_failed_call_moves_to_error_where_only_reset_brings_it_back() {
        let (mut i, log) = initialized();
        i.run(Call::SetReal, |i| {
            i.set(&[Var::U.index() as u32], ValueType::Real, |_| -1.0)
        })
        .unwrap();
        assert_eq!(
            i.run(Call::DoStep, |i| i.do_step(0.0, 0.1)),
            Err(Status::Error)
        );
        assert_eq!(i.state(), v2::State::Error);
        assert!(log.0.borrow().last().unwrap().1.contains("u is negative"));
        assert_eq!(
            i.run(Call::DoStep, |i| i.do_step(0.0, 0.1)),
            Err(Status::Error)
        );
        // Getters still answer, with the outputs as they were for the inputs of the failed step.
        let mut y = f64::NAN;
        i.run(Call::GetReal, |i| {
            i.get(&[Var::Y.index() as u32], ValueType::Real, |_, x| y = x)
        })
        .unwrap();
        assert_eq!(y, -2.0);
        i.run(Call::Reset, |i| i.reset()).unwrap();
        assert_eq!(i.state(), v2::State::Instantiated);
    }

    #[test]
    fn a_set_is_checked_against_the_state_it_happens_in() {
        let (mut i, _) = instance();
        let gain = [Var::Gain.index() as u32];
        i.run(Call::SetReal, |i| i.set(&gain, ValueType::Real, |_| 3.0))
            .unwrap();
        let (mut i, _) = initialized();
        // Tunable: settable between steps too; an output never.
        i.run(Call::SetReal, |i| i.set(&gain, ValueType::Real, |_| 4.0))
            .unwrap();
        let y = [Var::Y.index() as u32];
        assert_eq!(
            i.run(Call::SetReal, |i| i.set(&y, ValueType::Real, |_| 1.0)),
            Err(Status::Error)
        );
    }

    #[test]
    fn a_state_saved_and_serialized_restores_the_time_and_values() {
        let (mut i, _) = initialized();
        let u = [Var::U.index() as u32];
        i.run(Call::SetReal, |i| i.set(&u, ValueType::Real, |_| 1.5))
            .unwrap();
        i.run(Call::DoStep, |i| i.do_step(0.0, 0.25)).unwrap();
        let s = i
            .run(Call::GetFmuState, |i| i.get_fmu_state(None))
            .unwrap()
            .unwrap();
        let bytes = i.serialize(&s).unwrap();
        i.run(Call::SetReal, |i| i.set(&u, ValueType::Real, |_| 7.0))
            .unwrap();
        i.run(Call::DoStep, |i| i.do_step(0.25, 0.25)).unwrap();
        let back = i.deserialize(&bytes).unwrap();
        i.run(Call::SetFmuState, |i| i.set_fmu_state(&back))
            .unwrap();
        assert_eq!(i.time(), 0.25);
        let mut y = 0.0;
        i.run(Call::GetReal, |i| {
            i.get(&[Var::Y.index() as u32], ValueType::Real, |_, x| y = x)
        })
        .unwrap();
        assert_eq!(y, 3.0);
        let mut bad = bytes.clone();
        *bad.last_mut().unwrap() ^= 1;
        match i.deserialize(&bad) {
            Err(e) => assert!(e.contains("checksum"), "{e}"),
            Ok(_) => panic!("corrupted bytes were accepted"),
        }
    }
}
