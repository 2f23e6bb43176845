//! The FMI 3.0 Co-Simulation face on the safe side of the C ABI: the calls FMI 3 adds or
//! changes, over the instance shared with FMI 2 ([`crate::fmi::instance`]), under the state machine
//! of [`crate::fmi::v3::machine`]. The C ABI is in [`crate::fmi::v3::ffi`].
//!
//! What differs from FMI 2:
//! - variables are addressed as in [`crate::fmi::v3::variables`]: an array is one variable, its
//!   values passed together, and every get/set checks `nValues`;
//! - types: Float64 (Real), Int32 (Integer), Int64 (enumerations) and Boolean;
//! - the life cycle: `fmi3EnterInitializationMode` takes the experiment's times, and with
//!   `eventModeUsed` the instance goes through Event Mode;
//! - the sample clock of a model that declares a sample period (see below);
//! - a saved FMU state also holds the state machine's state and the clock, so that restoring
//!   one continues from there (also after an error).
//!
//! # The sample clock
//!
//! A model that declares its sample period `Ts` ([`Sampling::Period`](crate::fmi::model::Sampling))
//! has a periodic input clock of constant interval: `Ts`'s start value, ticking at
//! `t_k = startTime + k Ts`. Under an importer that passes `eventModeUsed = fmi3True`, the
//! samples are taken at the clock's activations and only there: at each `t_k` the importer
//! enters Event Mode, activates the clock (`fmi3SetClock`), sets the inputs, reads the clocked
//! outputs (computed for those inputs) and calls `fmi3UpdateDiscreteStates`, which takes the
//! sample; `fmi3DoStep` then only advances time with the outputs held, and refuses a step that
//! would pass a tick that was not taken. The parameter must then keep its start value (the
//! interval is constant). Under an importer that does not use event mode, the model samples by
//! itself, as in FMI 2: every sample instant inside a step is taken with the inputs held.
//!
//! Taking a sample is a step of the model of half a period from the tick: the model takes every
//! sample in `[t, t + h)` (its contract), so the step takes the one at the tick and holds it,
//! with exactly the arithmetic of the FMI 2 path.

pub mod ffi;
pub mod machine;
pub mod variables;
pub mod xml;

use crate::fmi::access::{check_element, check_settable_now};
use crate::fmi::codec::{StateReader, StateWriter};
use crate::fmi::host::ModelHost;
use crate::fmi::instance::{Face, Instance, Interface, Outcome, Phase, has_continuous_states};
use crate::fmi::logging::LogSink;
use crate::fmi::model::{Product, VarType};
use crate::fmi::snapshot;
use crate::fmi::v3::machine::{Call, State};
use crate::fmi::v3::variables::{CLOCK_NAME, Clock3, Layout3, Named, Variable3, code, type_name3};

/// The FMI 3.0 face.
pub struct Fmi3;

/// Tag in the first word of every live FMI 3 instance.
pub const INSTANCE3_MAGIC: u64 = 0x494e_5354_464d_4933;
/// Tag in the first word of every FMI 3 saved state.
pub const SNAPSHOT3_MAGIC: u64 = 0x5354_4154_464d_4933;

/// A sample instant within this many periods of a time is at that time (as the models'
/// sample clocks count it).
const TICK_TOLERANCE: f64 = 1e-6;

/// The sample clock of an instance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClockRun {
    pub def: Clock3,
    /// The constant interval, s: the sample period's start value.
    pub interval: f64,
    /// Activated by the importer in the current Event Mode, not yet taken.
    pub active: bool,
    /// Index of the next tick to take.
    pub next_tick: u64,
}

/// What the FMI 3 calls keep beside the shared instance.
pub struct Fmi3Data {
    pub event_mode_used: bool,
    pub layout: Layout3,
    pub clock: Option<ClockRun>,
    /// Instantiated by `fmi3InstantiateModelExchange` (its Event Mode needs no
    /// `eventModeUsed`).
    pub model_exchange: bool,
    /// The value indices of a derivative call's unknowns and knowns (FMI 3 names an array
    /// by one value reference), kept so that the calls allocate nothing.
    unknowns: Vec<u32>,
    knowns: Vec<u32>,
}

impl Fmi3Data {
    /// Whether samples are taken at clock activations (an importer in event mode).
    fn clocked(&self) -> bool {
        self.event_mode_used && self.clock.is_some()
    }
}

/// What a saved FMU state keeps of the face.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Saved3 {
    pub state: State,
    pub active: bool,
    pub next_tick: u64,
}

impl Face for Fmi3 {
    type State = State;
    type Call = Call;
    type Data = Fmi3Data;
    type Saved = Saved3;
    const INSTANCE_MAGIC: u64 = INSTANCE3_MAGIC;
    const SNAPSHOT_MAGIC: u64 = SNAPSHOT3_MAGIC;
    const INITIAL: State = State::Instantiated;
    const FAILED: State = State::Failed;

    fn call_name(call: Call) -> &'static str {
        call.name()
    }

    fn allowed(call: Call, state: State) -> bool {
        call.allowed_in(state)
    }

    fn refusal(call: Call, state: State) -> String {
        call.refusal(state).unwrap_or_default()
    }

    fn interface_refusal(call: Call, interface: Interface) -> Option<&'static str> {
        use crate::fmi::v3::machine::Interface as Of;
        match (interface, call.interface()) {
            (Interface::ModelExchange, Some(Of::CoSimulation)) => Some(
                "a Co-Simulation function, and this instance was instantiated for Model Exchange",
            ),
            (Interface::CoSimulation, Some(Of::ModelExchange)) => Some(
                "a Model Exchange function, and this instance was instantiated for Co-Simulation",
            ),
            (_, Some(Of::ScheduledExecution)) => Some(
                "a Scheduled Execution function; these FMUs do not support Scheduled Execution",
            ),
            _ => None,
        }
    }

    fn phase(state: State) -> Phase {
        match state {
            State::Instantiated => Phase::Instantiated,
            State::InitializationMode => Phase::Initialization,
            State::EventMode | State::StepMode | State::ContinuousTimeMode => Phase::Simulation,
            State::Terminated => Phase::Terminated,
            State::Failed => Phase::Failed,
        }
    }

    fn reset(data: &mut Fmi3Data) {
        if let Some(c) = &mut data.clock {
            c.active = false;
            c.next_tick = 0;
        }
    }

    fn save(data: &Fmi3Data, state: State) -> Saved3 {
        let (active, next_tick) = data.clock.map_or((false, 0), |c| (c.active, c.next_tick));
        Saved3 {
            state,
            active,
            next_tick,
        }
    }

    fn admits(data: &Fmi3Data, saved: &Saved3) -> Outcome {
        let me_state = matches!(saved.state, State::ContinuousTimeMode);
        let cs_state = matches!(saved.state, State::StepMode);
        if (me_state && !data.model_exchange) || (cs_state && data.model_exchange) {
            return Err(format!(
                "the FMU state was saved in {}, which an instance of this interface does not have",
                saved.state.name()
            ));
        }
        if saved.state == State::EventMode && !data.event_mode_used && !data.model_exchange {
            return Err(
                "the FMU state was saved in Event Mode, which this instance does not use \
                 (eventModeUsed = fmi3False)"
                    .into(),
            );
        }
        if data.clock.is_none() && (saved.active || saved.next_tick != 0) {
            return Err("the FMU state holds a clock, which this model has not".into());
        }
        Ok(())
    }

    fn restore(data: &mut Fmi3Data, saved: &Saved3, _: State) -> State {
        if let Some(c) = &mut data.clock {
            c.active = saved.active;
            c.next_tick = saved.next_tick;
        }
        saved.state
    }

    const OWNER_TAG: &'static str = snapshot::FMI3_TAG;

    fn write_saved(saved: &Saved3, w: &mut StateWriter) {
        w.u32(saved.state.tag());
        w.bool(saved.active);
        w.u64(saved.next_tick);
    }

    fn read_saved(r: &mut StateReader) -> Outcome<Saved3> {
        let tag = r.u32()?;
        let state = State::from_tag(tag)
            .ok_or_else(|| format!("serialized state holds an unknown FMI 3 state {tag}"))?;
        Ok(Saved3 {
            state,
            active: r.bool()?,
            next_tick: r.u64()?,
        })
    }
}

/// The type of the values an FMI 3 get or set call passes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Type3 {
    Float64,
    Int32,
    /// Enumerations (FMI 3 reads and writes them as Int64).
    Int64,
    Boolean,
    /// A type no variable of these models has (Float32, Int8, ..., String, Binary).
    Absent(&'static str),
}

impl Type3 {
    fn matches(self, ty: VarType) -> bool {
        matches!(
            (self, ty),
            (Type3::Float64, VarType::Real)
                | (Type3::Int32, VarType::Integer)
                | (Type3::Int64, VarType::Enumeration(_))
                | (Type3::Boolean, VarType::Boolean)
        )
    }

    /// The [`code`] of the variables of this type (none for an absent type).
    fn code(self) -> u8 {
        match self {
            Type3::Float64 => code::REAL,
            Type3::Int32 => code::INTEGER,
            Type3::Int64 => code::ENUMERATION,
            Type3::Boolean => code::BOOLEAN,
            Type3::Absent(_) => u8::MAX,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Type3::Float64 => "Float64",
            Type3::Int32 => "Int32",
            Type3::Int64 => "Int64",
            Type3::Boolean => "Boolean",
            Type3::Absent(n) => n,
        }
    }
}

/// The function that reads or writes a variable of type `ty`.
fn accessor(ty: VarType) -> &'static str {
    match ty {
        VarType::Real => "fmi3GetFloat64/fmi3SetFloat64",
        VarType::Integer => "fmi3GetInt32/fmi3SetInt32",
        VarType::Enumeration(_) => "fmi3GetInt64/fmi3SetInt64",
        VarType::Boolean => "fmi3GetBoolean/fmi3SetBoolean",
    }
}

/// What the outputs of `fmi3DoStep` report.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepOutcome {
    pub event_handling_needed: bool,
    pub terminate_simulation: bool,
    pub early_return: bool,
    pub last_successful_time: f64,
}

/// What the outputs of `fmi3UpdateDiscreteStates` report.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DiscreteOutcome {
    pub discrete_states_need_update: bool,
    pub terminate_simulation: bool,
    pub nominals_changed: bool,
    pub values_changed: bool,
    pub next_event_time: Option<f64>,
}

impl Instance<Fmi3> {
    /// An FMI 3 instance of `host`; refused if the importer wants event mode from a model
    /// without one, or the model's declarations break the sampling rules.
    pub fn new3(
        name: String,
        token: String,
        host: Box<dyn ModelHost>,
        sink: Box<dyn LogSink>,
        logging_on: bool,
        event_mode_used: bool,
    ) -> Outcome<Self> {
        Self::with_interface3(
            name,
            token,
            host,
            sink,
            logging_on,
            event_mode_used,
            Interface::CoSimulation,
        )
    }

    /// An FMI 3 instance for `interface`; a Model Exchange instance needs a model with
    /// continuous states (and has Event Mode whatever `event_mode_used` says).
    pub fn with_interface3(
        name: String,
        token: String,
        host: Box<dyn ModelHost>,
        sink: Box<dyn LogSink>,
        logging_on: bool,
        event_mode_used: bool,
        interface: Interface,
    ) -> Outcome<Self> {
        let model_exchange = interface == Interface::ModelExchange;
        if model_exchange && !has_continuous_states(&*host) {
            return Err(
                "this model has no continuous states and supports Co-Simulation only: use \
                 fmi3InstantiateCoSimulation"
                    .into(),
            );
        }
        let event_mode_used = event_mode_used && !model_exchange;
        let layout = Layout3::new(host.decls())?;
        let clock = match layout.clock {
            Some(def) => {
                let interval = host.values().raw(def.period_index);
                if !(interval > 0.0 && interval.is_finite()) {
                    return Err(format!(
                        "the sample period's start value {interval} is not a positive interval \
                         for the clock {CLOCK_NAME}"
                    ));
                }
                Some(ClockRun {
                    def,
                    interval,
                    active: false,
                    next_tick: 0,
                })
            }
            None => None,
        };
        if event_mode_used && clock.is_none() {
            return Err(
                "eventModeUsed = fmi3True, but this FMU has no Event Mode (hasEventMode = \
                 false): instantiate it with eventModeUsed = fmi3False"
                    .into(),
            );
        }
        let scalars: usize = layout.variables.iter().map(|v| v.count).sum();
        Ok(Instance::with_interface(
            name,
            token,
            host,
            sink,
            logging_on,
            Fmi3Data {
                event_mode_used,
                layout,
                clock,
                model_exchange,
                unknowns: Vec::with_capacity(scalars),
                knowns: Vec::with_capacity(scalars),
            },
            interface,
        ))
    }

    pub fn event_mode_used(&self) -> bool {
        self.face.event_mode_used
    }

    // ----- life cycle -------------------------------------------------------------------

    pub fn enter_initialization_mode3(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Outcome {
        self.setup_experiment(tolerance, start_time, stop_time)?;
        self.enter_initialization(State::InitializationMode);
        Ok(())
    }

    pub fn exit_initialization_mode3(&mut self) -> Outcome {
        if self.face.clocked() {
            let c = self.face.clock.expect("clocked");
            let period = self.host.values().raw(c.def.period_index);
            if period != c.interval {
                return Err(format!(
                    "{} = {period} s, but the clock {CLOCK_NAME} has the constant interval {} s \
                     (its start value): with eventModeUsed the samples follow the clock, so \
                     keep {} at {} or instantiate with eventModeUsed = fmi3False",
                    self.variables[c.def.period_index].name(),
                    c.interval,
                    self.variables[c.def.period_index].name(),
                    c.interval
                ));
            }
        }
        let to = match self.face.event_mode_used || self.face.model_exchange {
            true => State::EventMode,
            false => State::StepMode,
        };
        self.exit_initialization(to)
    }

    pub fn enter_event_mode(&mut self) -> Outcome {
        if !self.face.event_mode_used && !self.face.model_exchange {
            return Err(
                "the instance was created with eventModeUsed = fmi3False, so it has no Event \
                 Mode"
                    .into(),
            );
        }
        self.state = State::EventMode;
        Ok(())
    }

    pub fn enter_step_mode(&mut self) -> Outcome {
        if self.face.clock.is_some_and(|c| c.active) {
            return Err(format!(
                "the clock {CLOCK_NAME} is active: call fmi3UpdateDiscreteStates first, which \
                 takes its sample"
            ));
        }
        self.state = State::StepMode;
        Ok(())
    }

    pub fn terminate3(&mut self) -> Outcome {
        self.terminate_into(State::Terminated)
    }

    // ----- Model Exchange ---------------------------------------------------------------

    pub fn enter_continuous_time_mode3(&mut self) -> Outcome {
        self.state = State::ContinuousTimeMode;
        Ok(())
    }

    /// The value indices of the FMI 3 value references `vrs` (`what`: "unknown" or "known"),
    /// put in `into`: each must be a Float64 variable (an array gives all its elements).
    fn expand3(&self, vrs: &[u32], what: &str, into: &mut Vec<u32>) -> Outcome {
        into.clear();
        for &vr in vrs {
            match self.face.layout.slot(vr) {
                Some(s) if s.code == code::REAL => {
                    into.extend(s.first..s.first + s.count);
                }
                _ => return Err(self.not_differentiable(vr, what)),
            }
        }
        Ok(())
    }

    /// Why `vr` cannot be among the `what`s of a derivative call.
    #[cold]
    fn not_differentiable(&self, vr: u32, what: &str) -> String {
        let why = match self.face.layout.named(vr) {
            Named::Time => format!(
                "value reference {vr} is the independent variable time, not a state, input, \
                 state derivative or output"
            ),
            _ => match self.explain3(vr, Type3::Float64) {
                Err(e) => e,
                Ok(()) => format!("value reference {vr} is not a Float64 variable"),
            },
        };
        format!("{what}s: {why}")
    }

    /// `fmi3GetDirectionalDerivative` ([`Product::Directional`]: `sensitivity = J seed`) and
    /// `fmi3GetAdjointDerivative` ([`Product::Adjoint`]: `sensitivity = seedᵀ J`, that is
    /// `Jᵀ seed`) for `J = ∂unknowns/∂knowns`, with FMI 3's arrays: an array named among the
    /// unknowns or knowns stands for all its elements, and `seed` and `sensitivity` hold one
    /// value per element (`nSeed` and `nSensitivity`, checked).
    pub fn derivative3(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
        sensitivity: &mut [f64],
        product: Product,
    ) -> Outcome {
        let mut u = std::mem::take(&mut self.face.unknowns);
        let mut k = std::mem::take(&mut self.face.knowns);
        let result = self
            .expand3(unknowns, "unknown", &mut u)
            .and_then(|()| self.expand3(knowns, "known", &mut k))
            .and_then(|()| {
                let (n_seed, n_sens) = match product {
                    Product::Directional => (k.len(), u.len()),
                    Product::Adjoint => (u.len(), k.len()),
                };
                if seed.len() != n_seed || sensitivity.len() != n_sens {
                    let (of_seed, of_sens) = match product {
                        Product::Directional => ("knowns", "unknowns"),
                        Product::Adjoint => ("unknowns", "knowns"),
                    };
                    return Err(format!(
                        "nSeed = {} and nSensitivity = {}, but the {of_seed} hold {n_seed} values \
                         and the {of_sens} {n_sens}",
                        seed.len(),
                        sensitivity.len()
                    ));
                }
                self.jacobian_product(&u, &k, seed, sensitivity, product)
            });
        self.face.unknowns = u;
        self.face.knowns = k;
        result
    }

    // ----- the sample clock -------------------------------------------------------------

    fn the_clock(&self, vr: u32) -> Outcome<ClockRun> {
        match (self.face.layout.named(vr), self.face.clock) {
            (Named::Clock(_), Some(c)) => Ok(c),
            _ => Err(match self.face.clock {
                Some(c) => format!(
                    "value reference {vr} is not a clock (the clock {CLOCK_NAME} is {})",
                    c.def.vr
                ),
                None => format!("value reference {vr} is not a clock: this model has no clocks"),
            }),
        }
    }

    /// The time of tick `k`.
    fn tick_time(&self, c: &ClockRun, k: u64) -> f64 {
        self.start_time + k as f64 * c.interval
    }

    pub fn set_clock(&mut self, vrs: &[u32], active: impl Fn(usize) -> bool) -> Outcome {
        for (i, &vr) in vrs.iter().enumerate() {
            let c = self.the_clock(vr)?;
            if !active(i) {
                return Err(format!(
                    "the clock {CLOCK_NAME} cannot be deactivated (canBeDeactivated = false)"
                ));
            }
            if !self.face.event_mode_used {
                return Err("clocks are activated only under eventModeUsed = fmi3True".into());
            }
            if c.active {
                continue;
            }
            let due = self.tick_time(&c, c.next_tick);
            if (self.time - due).abs() > TICK_TOLERANCE * c.interval {
                return Err(format!(
                    "the clock {CLOCK_NAME} ticks at t = startTime + k {} s; its next tick is at \
                     t = {due}, not at the current time t = {}",
                    c.interval, self.time
                ));
            }
        }
        if let Some(c) = &mut self.face.clock
            && !vrs.is_empty()
        {
            c.active = true;
            self.dirty = true;
        }
        Ok(())
    }

    /// `fmi3GetClock`: this FMU's only clock is an input clock, which the importer activates.
    pub fn get_clock(&self, vrs: &[u32]) -> Outcome {
        match vrs.first() {
            None => Ok(()),
            Some(&vr) => {
                self.the_clock(vr)?;
                Err(format!(
                    "{CLOCK_NAME} is an input clock (the importer activates it with \
                     fmi3SetClock); fmi3GetClock reads output clocks, and this FMU has none"
                ))
            }
        }
    }

    /// The interval of each clock in `vrs` (all qualified `fmi3IntervalUnchanged`: the
    /// interval is constant).
    pub fn interval(&self, vrs: &[u32], mut write: impl FnMut(usize, f64)) -> Outcome {
        for (i, &vr) in vrs.iter().enumerate() {
            write(i, self.the_clock(vr)?.interval);
        }
        Ok(())
    }

    /// The shift of each clock in `vrs`: 0 (the first tick is at the start time).
    pub fn shift(&self, vrs: &[u32], mut write: impl FnMut(usize, f64)) -> Outcome {
        for (i, &vr) in vrs.iter().enumerate() {
            self.the_clock(vr)?;
            write(i, 0.0);
        }
        Ok(())
    }

    /// Setting an interval or a shift: a constant clock has neither to set.
    pub fn set_timing(&self, vrs: &[u32], what: &str) -> Outcome {
        match vrs.first() {
            None => Ok(()),
            Some(&vr) => {
                let c = self.the_clock(vr)?;
                Err(format!(
                    "the clock {CLOCK_NAME} is constant (interval {} s, shift 0 s): its {what} \
                     cannot be set",
                    c.interval
                ))
            }
        }
    }

    /// `fmi3UpdateDiscreteStates`: takes the sample of an active clock.
    pub fn update_discrete_states(&mut self) -> Outcome<DiscreteOutcome> {
        if let Some(c) = self.face.clock
            && c.active
        {
            self.refresh()?;
            let t = self.time;
            if let Err(reason) = self.host.do_step(t, 0.5 * c.interval) {
                return Err(format!("the sample at t = {t} failed: {reason}"));
            }
            if let Some(c) = &mut self.face.clock {
                c.active = false;
                c.next_tick += 1;
            }
            self.dirty = true;
        }
        Ok(DiscreteOutcome::default())
    }

    // ----- stepping ---------------------------------------------------------------------

    pub fn do_step3(&mut self, t: f64, h: f64) -> Outcome<StepOutcome> {
        if self.face.clocked() && h.is_finite() && h > 0.0 {
            let c = self.face.clock.expect("clocked");
            let due = self.tick_time(&c, c.next_tick);
            let tol = TICK_TOLERANCE * c.interval;
            if due < t + h - tol {
                let what = match (due - t).abs() <= tol {
                    true => "is due now",
                    false => "lies inside the step",
                };
                return Err(format!(
                    "the tick of the clock {CLOCK_NAME} at t = {due} {what} (step from {t} by \
                     {h}): under eventModeUsed, enter Event Mode at each tick, activate the \
                     clock (fmi3SetClock) and call fmi3UpdateDiscreteStates, or stop the step at \
                     the tick"
                ));
            }
        }
        self.do_step(t, h)?;
        Ok(StepOutcome {
            last_successful_time: self.last_successful_time(),
            ..StepOutcome::default()
        })
    }

    // ----- values -----------------------------------------------------------------------

    /// The values behind `vr` for a call of type `kind` (whose [`code`] is `kc`): `count`
    /// values from value index `first` (time: `first` is [`TIME`]), or `None` when the call
    /// is refused ([`explain3`](Self::explain3) then says why). One indexed load in the usual
    /// case. `clocked`: whether clocked variables are out of reach now.
    #[inline(always)]
    fn lookup3(&self, vr: u32, kc: u8, clocked: bool) -> Option<(usize, usize)> {
        let s = self.face.layout.slot(vr)?;
        if s.code == kc && !(s.clocked && clocked) {
            Some((s.first as usize, s.count as usize))
        } else if s.code == code::TIME && kc == code::REAL {
            Some((TIME, 1))
        } else {
            None
        }
    }

    /// Whether clocked variables cannot be accessed now (an importer in event mode, outside
    /// Event Mode with the clock active, Initialization Mode, or before and after the run).
    fn clocked_out_of_reach(&self) -> bool {
        self.face.clocked()
            && match self.state {
                State::StepMode => true,
                State::EventMode => !self.face.clock.is_some_and(|c| c.active),
                _ => false,
            }
    }

    /// The values of `vrs` for `kind`, each reference checked, with `n_values` their number
    /// (`clocked`: [`clocked_out_of_reach`](Self::clocked_out_of_reach)).
    fn check_n_values(&self, vrs: &[u32], kind: Type3, n_values: usize, clocked: bool) -> Outcome {
        let kc = kind.code();
        let mut n = 0;
        for &vr in vrs {
            match self.lookup3(vr, kc, clocked) {
                Some((_, count)) => n += count,
                None => return self.explain3(vr, kind),
            }
        }
        if n != n_values {
            return Err(format!(
                "nValues = {n_values}, but the {} value references given hold {n} values",
                vrs.len()
            ));
        }
        Ok(())
    }

    /// Why [`lookup3`](Self::lookup3) refused `vr` for `kind`: every check spelled out.
    #[cold]
    fn explain3(&self, vr: u32, kind: Type3) -> Outcome {
        match self.face.layout.named(vr) {
            Named::Variable(v) => {
                if !kind.matches(v.decl.ty) {
                    return Err(format!(
                        "value reference {vr} ({}) is {}, not {} (use {})",
                        v.name(),
                        type_name3(v.decl.ty),
                        kind.name(),
                        accessor(v.decl.ty)
                    ));
                }
                self.clocked_access(v)?;
                Err(format!(
                    "value reference {vr} ({}) cannot be accessed now",
                    v.name()
                ))
            }
            Named::Time => match kind {
                Type3::Float64 => Err(format!(
                    "value reference {vr} (time) cannot be accessed now"
                )),
                _ => Err(format!(
                    "value reference {vr} (time) is Float64, not {}",
                    kind.name()
                )),
            },
            Named::Clock(_) => Err(format!(
                "value reference {vr} ({CLOCK_NAME}) is a Clock: use fmi3SetClock, \
                 fmi3GetIntervalDecimal and fmi3GetShiftDecimal"
            )),
            Named::Element(v, k) => Err(format!(
                "value reference {vr} is element {k} of the array {} (value reference {}): FMI 3 \
                 reads and writes an array whole, by its own value reference",
                v.name(),
                v.vr
            )),
            Named::Unknown => Err(format!("unknown value reference {vr}")),
        }
    }

    /// Clocked variables of an importer in event mode: only while the clock is active (and
    /// before and after the simulation), as the standard says.
    fn clocked_access(&self, v: &Variable3) -> Outcome {
        if !(v.clocked && self.face.clocked()) {
            return Ok(());
        }
        let active = self.face.clock.is_some_and(|c| c.active);
        match (self.state, active) {
            (State::StepMode, _) | (State::EventMode, false) => Err(format!(
                "{} is clocked by {CLOCK_NAME}: under eventModeUsed it is accessed in Event \
                 Mode while the clock is active (or in Initialization Mode)",
                v.name()
            )),
            _ => Ok(()),
        }
    }

    /// Reads the values of `vrs` (arrays whole, in order), the i-th value to `write(i, x)`;
    /// `n_values` must be their number.
    pub fn get3(
        &mut self,
        vrs: &[u32],
        n_values: usize,
        kind: Type3,
        mut write: impl FnMut(usize, f64),
    ) -> Outcome {
        let (kc, clocked) = (kind.code(), self.clocked_out_of_reach());
        if vrs.is_empty() {
            return self.check_n_values(vrs, kind, n_values, clocked);
        }
        // One pass checks and copies (on an error the values written are undefined, as the
        // standard allows); the outputs are brought up to date first.
        self.refresh()?;
        if self.continuous.count() != 0 {
            // A derivative variable costs an evaluation of the dynamics: only when read.
            for &vr in vrs {
                if let Some(s) = self.face.layout.slot(vr)
                    && s.code == kc
                    && kc == code::REAL
                    && self.variables[s.first as usize].decl.derivative.is_some()
                {
                    self.refresh_derivatives(&[s.first])?;
                    break;
                }
            }
        }
        let values = self.host.values().as_slice();
        let mut i = 0;
        for &vr in vrs {
            match self.lookup3(vr, kc, clocked) {
                Some((_, count)) if i + count > n_values => {
                    return self.check_n_values(vrs, kind, n_values, clocked);
                }
                Some((TIME, _)) => {
                    write(i, self.time);
                    i += 1;
                }
                Some((first, count)) => {
                    for &x in &values[first..first + count] {
                        write(i, x);
                        i += 1;
                    }
                }
                None => return self.explain3(vr, kind),
            }
        }
        match i == n_values {
            true => Ok(()),
            false => self.check_n_values(vrs, kind, n_values, clocked),
        }
    }

    /// Sets the values of `vrs` (arrays whole, in order), the i-th being `read(i)`; `n_values`
    /// must be their number. Every value is checked first: on any error nothing is stored.
    pub fn set3(
        &mut self,
        vrs: &[u32],
        n_values: usize,
        kind: Type3,
        read: impl Fn(usize) -> f64,
    ) -> Outcome {
        // One pass checks the references, their number of values and every value; nothing
        // is stored unless all pass.
        let phase = self.set_phase();
        let (kc, clocked) = (kind.code(), self.clocked_out_of_reach());
        let mut i = 0;
        for &vr in vrs {
            match self.lookup3(vr, kc, clocked) {
                Some((TIME, _)) => {
                    return Err(format!(
                        "value reference {vr} is the independent variable time, which only \
                         fmi3DoStep advances"
                    ));
                }
                Some((first, count)) => {
                    if i + count > n_values {
                        return self.check_n_values(vrs, kind, n_values, clocked);
                    }
                    // The elements of an array share causality and variability: settable is
                    // asked once per variable, each value is checked.
                    check_settable_now(vr, &self.variables[first], phase)?;
                    for d in &self.variables[first..first + count] {
                        check_element(vr, d, read(i))?;
                        i += 1;
                    }
                }
                None => return self.explain3(vr, kind),
            }
        }
        if i != n_values {
            return self.check_n_values(vrs, kind, n_values, clocked);
        }
        let values = self.host.values_mut().as_mut_slice();
        let mut i = 0;
        for &vr in vrs {
            let s = self.face.layout.slot(vr).expect("checked");
            let first = s.first as usize;
            for x in &mut values[first..first + s.count as usize] {
                *x = read(i);
                i += 1;
            }
        }
        if !vrs.is_empty() {
            self.dirty = true;
            self.continuous.stale = true;
        }
        Ok(())
    }
}

/// The `first` of the independent variable in [`Instance::lookup3`].
const TIME: usize = usize::MAX;

#[cfg(test)]
mod tests {
    use std::cell::RefCell;
    use std::rc::Rc;

    use super::*;
    use crate::fmi::host::Host;
    use crate::fmi::logging::Category;
    use crate::fmi::model::{Diagnostics, FmuModel, ModelResult, VarDecl};
    use crate::fmi::status::Status;
    use crate::fmi::values::Values;

    crate::declare_variables! {
        struct Var: VARIABLES {
            U[2] => dimensionless_input("u", 0.0, "Input {i}"),
            Y[2] => dimensionless_output("y", "Sum of the inputs, joint {i}").clocked(),
            N => dimensionless_output("n", "Samples taken"),
            Ts => parameter("ts", 0.5, "s", "Sample period").sample_period(),
        }
    }

    /// Samples u at t0 + k ts into y (zero-order hold) and counts the samples.
    #[derive(Clone)]
    struct Sampler {
        next: u64,
        t0: f64,
        held: [f64; 2],
        fresh: bool,
    }

    impl FmuModel for Sampler {
        const IDENTIFIER: &'static str = "Sampler";
        const DESCRIPTION: &'static str = "y = u sampled every ts";
        const DOCUMENTATION: &'static str = "";
        const VARIABLES: &'static [VarDecl] = VARIABLES;
        fn new(_: &Values) -> Self {
            Sampler {
                next: 0,
                t0: 0.0,
                held: [0.0; 2],
                fresh: true,
            }
        }
        fn initialize(&mut self, t: f64, _: &mut Values, _: &mut dyn Diagnostics) -> ModelResult {
            self.t0 = t;
            Ok(())
        }
        fn update_outputs(&mut self, _: f64, v: &mut Values) {
            let y = if self.fresh {
                v.get_array(Var::U)
            } else {
                self.held
            };
            v.set_array(Var::Y, &y);
            v.set(Var::N, self.next as f64);
        }
        fn do_step(&mut self, t: f64, h: f64, v: &mut Values) -> ModelResult {
            let ts = v.get(Var::Ts);
            let end = ((t + h - self.t0) / ts - 1e-6).ceil() as u64;
            while self.next < end {
                self.held = v.get_array(Var::U);
                self.next += 1;
            }
            self.fresh = self.next as f64 <= (t + h - self.t0) / ts + 1e-6;
            Ok(())
        }
        fn save_state(&self, w: &mut StateWriter) {
            w.u64(self.next);
        }
        fn load_state(&mut self, r: &mut StateReader) -> ModelResult {
            self.next = r.u64()?;
            Ok(())
        }
    }

    #[derive(Clone, Default)]
    struct Log(Rc<RefCell<Vec<String>>>);

    impl LogSink for Log {
        fn log(&self, _: Status, _: Category, message: &str) {
            self.0.borrow_mut().push(message.to_string());
        }
    }

    fn instance(event_mode: bool) -> (Instance<Fmi3>, Log) {
        let log = Log::default();
        let i = Instance::new3(
            "test".into(),
            "{token}".into(),
            Box::new(Host::<Sampler>::new()),
            Box::new(log.clone()),
            false,
            event_mode,
        )
        .unwrap();
        (i, log)
    }

    fn run<T>(
        i: &mut Instance<Fmi3>,
        c: Call,
        f: impl FnOnce(&mut Instance<Fmi3>) -> Outcome<T>,
    ) -> T {
        i.run(c, f)
            .unwrap_or_else(|s| panic!("{} gave {s:?}", c.name()))
    }

    fn y(i: &mut Instance<Fmi3>) -> [f64; 2] {
        let mut y = [0.0; 2];
        run(i, Call::GetFloat64, |i| {
            i.get3(&[2], 2, Type3::Float64, |k, x| y[k] = x)
        });
        y
    }

    fn set_u(i: &mut Instance<Fmi3>, u: [f64; 2]) {
        run(i, Call::SetFloat64, |i| {
            i.set3(&[0], 2, Type3::Float64, |k| u[k])
        });
    }

    #[test]
    fn arrays_are_read_and_written_whole_and_n_values_is_checked() {
        let (mut i, log) = instance(false);
        run(&mut i, Call::EnterInitializationMode, |i| {
            i.enter_initialization_mode3(None, 0.0, None)
        });
        set_u(&mut i, [1.0, 2.0]);
        run(&mut i, Call::ExitInitializationMode, |i| {
            i.exit_initialization_mode3()
        });
        assert_eq!(i.state(), State::StepMode);
        assert_eq!(y(&mut i), [1.0, 2.0]);
        let mut t = f64::NAN;
        run(&mut i, Call::GetFloat64, |i| {
            i.get3(&[6], 1, Type3::Float64, |_, x| t = x)
        });
        assert_eq!(t, 0.0, "time");
        for (vrs, n, needle) in [
            (&[0u32][..], 1, "nValues = 1"),
            (&[1], 1, "element 2 of the array u"),
            (&[7], 1, "is a Clock"),
            (&[9], 1, "unknown value reference 9"),
        ] {
            let (mut i, log) = instance(false);
            assert!(
                i.run(Call::SetFloat64, |i| i
                    .set3(vrs, n, Type3::Float64, |_| 1.0))
                    .is_err()
            );
            assert!(log.0.borrow().last().unwrap().contains(needle), "{needle}");
            assert_eq!(i.state(), State::Failed);
        }
        assert!(
            i.run(Call::GetInt64, |i| i.get3(&[0], 2, Type3::Int64, |_, _| ()))
                .is_err()
        );
        assert!(
            log.0
                .borrow()
                .last()
                .unwrap()
                .contains("use fmi3GetFloat64")
        );
    }

    #[test]
    fn without_event_mode_the_model_samples_by_itself() {
        let (mut i, _) = instance(false);
        run(&mut i, Call::EnterInitializationMode, |i| {
            i.enter_initialization_mode3(None, 0.0, None)
        });
        run(&mut i, Call::ExitInitializationMode, |i| {
            i.exit_initialization_mode3()
        });
        set_u(&mut i, [1.0, 1.0]);
        run(&mut i, Call::DoStep, |i| i.do_step3(0.0, 1.0));
        let mut n = 0.0;
        run(&mut i, Call::GetFloat64, |i| {
            i.get3(&[4], 1, Type3::Float64, |_, x| n = x)
        });
        assert_eq!(n, 2.0, "the samples at 0 and 0.5");
        assert!(
            i.run(Call::EnterEventMode, |i| i.enter_event_mode())
                .is_err()
        );
    }

    #[test]
    fn under_event_mode_samples_are_taken_at_the_clock_ticks_only() {
        let (mut i, log) = instance(true);
        run(&mut i, Call::EnterInitializationMode, |i| {
            i.enter_initialization_mode3(None, 0.0, None)
        });
        run(&mut i, Call::ExitInitializationMode, |i| {
            i.exit_initialization_mode3()
        });
        assert_eq!(i.state(), State::EventMode);
        // The tick at t = 0.
        run(&mut i, Call::SetClock, |i| i.set_clock(&[7], |_| true));
        set_u(&mut i, [3.0, 4.0]);
        assert_eq!(
            y(&mut i),
            [3.0, 4.0],
            "clocked outputs for the inputs just set"
        );
        run(&mut i, Call::UpdateDiscreteStates, |i| {
            i.update_discrete_states()
        });
        run(&mut i, Call::EnterStepMode, |i| i.enter_step_mode());
        set_u(&mut i, [5.0, 6.0]);
        run(&mut i, Call::DoStep, |i| i.do_step3(0.0, 0.25));
        run(&mut i, Call::DoStep, |i| i.do_step3(0.25, 0.25));
        // Stepping past the tick at 0.5 without taking it is refused.
        let j = i.get_fmu_state(None).unwrap().unwrap();
        assert!(i.run(Call::DoStep, |i| i.do_step3(0.5, 0.5)).is_err());
        assert!(log.0.borrow().last().unwrap().contains("is due now"));
        // A saved state restores the state machine too, after an error.
        assert_eq!(i.state(), State::Failed);
        run(&mut i, Call::SetFmuState, |i| i.set_fmu_state(&j));
        assert_eq!(i.state(), State::StepMode);
        // Clocked outputs are read in Event Mode with the clock active.
        assert!(
            i.run(Call::GetFloat64, |i| i.get3(
                &[2],
                2,
                Type3::Float64,
                |_, _| ()
            ))
            .is_err()
        );
        assert!(
            log.0
                .borrow()
                .last()
                .unwrap()
                .contains("clocked by sample_clock")
        );
        run(&mut i, Call::SetFmuState, |i| i.set_fmu_state(&j));
        run(&mut i, Call::EnterEventMode, |i| i.enter_event_mode());
        run(&mut i, Call::SetClock, |i| i.set_clock(&[7], |_| true));
        assert_eq!(y(&mut i), [5.0, 6.0]);
        run(&mut i, Call::UpdateDiscreteStates, |i| {
            i.update_discrete_states()
        });
        let mut n = 0.0;
        run(&mut i, Call::GetFloat64, |i| {
            i.get3(&[4], 1, Type3::Float64, |_, x| n = x)
        });
        assert_eq!(n, 2.0);
        // A second activation at the same instant is not the next tick.
        assert!(
            i.run(Call::SetClock, |i| i.set_clock(&[7], |_| true))
                .is_err()
        );
        assert!(
            log.0
                .borrow()
                .last()
                .unwrap()
                .contains("next tick is at t = 1")
        );
        // Serialized, the state carries the face's part, and only this face reads it.
        let bytes = i.serialize(&j).unwrap();
        let back = i.deserialize(&bytes).unwrap();
        assert_eq!(back.face, j.face);
        assert!(i.deserialize(&bytes[..bytes.len() - 1]).is_err());
    }

    #[test]
    fn the_interval_is_constant_and_the_period_must_keep_its_start() {
        let (mut i, _) = instance(true);
        run(&mut i, Call::EnterInitializationMode, |i| {
            i.enter_initialization_mode3(None, 0.0, None)
        });
        let mut x = 0.0;
        run(&mut i, Call::GetIntervalDecimal, |i| {
            i.interval(&[7], |_, v| x = v)
        });
        assert_eq!(x, 0.5);
        assert!(
            i.run(Call::SetIntervalDecimal, |i| i.set_timing(&[7], "interval"))
                .is_err()
        );
        let (mut i, log2) = instance(true);
        run(&mut i, Call::EnterInitializationMode, |i| {
            i.enter_initialization_mode3(None, 0.0, None)
        });
        run(&mut i, Call::SetFloat64, |i| {
            i.set3(&[5], 1, Type3::Float64, |_| 0.25)
        });
        assert!(
            i.run(Call::ExitInitializationMode, |i| i
                .exit_initialization_mode3())
                .is_err()
        );
        assert!(
            log2.0
                .borrow()
                .last()
                .unwrap()
                .contains("constant interval 0.5")
        );
    }
}
