//! The one table of the FMI functions: for each operation its C name in FMI 2.0 and in FMI 3.0,
//! the phases it is allowed in, and the interface it belongs to. The state machine
//! (`Instance::require`) reads the phases from here, the messages name the
//! function by the caller's version, and the loaders and tests read the exported names
//! ([`Func::exported`]) from here (after the Modelica Reference-FMUs' `MASK_fmi2SetReal`).

use std::os::raw::c_int;

/// Which FMI version a C layer (and the instance it created) speaks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Version {
    Fmi2,
    Fmi3,
}

/// Where the instance is in the FMI 2.0 state machines (Co-Simulation: Instantiated →
/// InitializationMode → StepComplete → Terminated; Model Exchange: Instantiated →
/// InitializationMode → EventMode ⇄ ContinuousTimeMode → Terminated). A refused call leaves it
/// where it was; fmi2Discard leaves it in `StepComplete` at the last successful time.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    Instantiated = 0,
    InitializationMode = 1,
    StepComplete = 2,
    Terminated = 3,
    EventMode = 4,
    ContinuousTimeMode = 5,
}

impl Phase {
    pub fn from_u8(v: u8) -> Option<Phase> {
        Some(match v {
            0 => Phase::Instantiated,
            1 => Phase::InitializationMode,
            2 => Phase::StepComplete,
            3 => Phase::Terminated,
            4 => Phase::EventMode,
            5 => Phase::ContinuousTimeMode,
            _ => return None,
        })
    }

    /// The name of the phase in the standard of `version` (FMI 3.0 calls StepComplete "Step Mode").
    pub(crate) fn name(self, version: Version) -> &'static str {
        match self {
            Phase::Instantiated => "Instantiated",
            Phase::InitializationMode => "InitializationMode",
            Phase::StepComplete if version == Version::Fmi3 => "StepMode",
            Phase::StepComplete => "StepComplete",
            Phase::Terminated => "Terminated",
            Phase::EventMode => "EventMode",
            Phase::ContinuousTimeMode => "ContinuousTimeMode",
        }
    }

    /// Is the instance initialized (past fmi2ExitInitializationMode)?
    pub fn initialized(self) -> bool {
        matches!(self, Phase::StepComplete | Phase::Terminated | Phase::EventMode | Phase::ContinuousTimeMode)
    }

    /// Can an instance of `interface` be in this phase?
    pub fn belongs_to(self, interface: Interface) -> bool {
        match self {
            Phase::Instantiated | Phase::InitializationMode | Phase::Terminated => true,
            Phase::StepComplete => interface == Interface::CoSimulation,
            Phase::EventMode | Phase::ContinuousTimeMode => interface == Interface::ModelExchange,
        }
    }
}

/// Which interface an instance was created for (`fmuType` of fmi2Instantiate; which
/// fmi3Instantiate* function).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interface {
    CoSimulation,
    ModelExchange,
}

/// The status of a safe-Rust operation, mapped 1:1 to fmi2Status and fmi3Status (the same
/// numbers in both versions; FMI 2.0's fmi2Pending is never returned).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Status {
    Ok,
    Warning,
    Discard,
    Error,
    Fatal,
}

impl Status {
    /// The C value (`fmi2OK` = `fmi3OK` = 0, ..., `fmi2Fatal` = `fmi3Fatal` = 4).
    pub fn to_c(self) -> c_int {
        match self {
            Status::Ok => 0,
            Status::Warning => 1,
            Status::Discard => 2,
            Status::Error => 3,
            Status::Fatal => 4,
        }
    }
}

use Phase::*;

/// Every phase: functions that may be called whenever the instance exists.
const ANY: &[Phase] = &[Instantiated, InitializationMode, StepComplete, Terminated, EventMode, ContinuousTimeMode];
/// Where variables are set (which ones, the causality decides).
const SET: &[Phase] = &[Instantiated, InitializationMode, StepComplete, EventMode, ContinuousTimeMode];
const RUNNING: &[Phase] = &[StepComplete, EventMode, ContinuousTimeMode];
const ME_RUNNING: &[Phase] = &[EventMode, ContinuousTimeMode];
/// Where Model Exchange states and derivatives can be read.
const ME_READ: &[Phase] = &[InitializationMode, EventMode, ContinuousTimeMode, Terminated];
const ME_NOMINALS: &[Phase] = &[Instantiated, InitializationMode, EventMode, ContinuousTimeMode, Terminated];
const CS_DONE: &[Phase] = &[StepComplete, Terminated];
/// Functions of capabilities the FMU does not have: refused in every phase (with the reason).
const NEVER: &[Phase] = &[];

macro_rules! funcs {
    ($($(#[$m:meta])* $f:ident => $fmi2:expr, $fmi3:expr, $phases:expr, $iface:expr;)*) => {
        /// An FMI operation (one row of the table).
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        pub enum Func { $($(#[$m])* $f,)* }

        impl Func {
            pub const ALL: &'static [Func] = &[$(Func::$f,)*];

            /// The C names, FMI 2.0 and FMI 3.0 (`""`: not in that version).
            pub const fn c_names(self) -> (&'static str, &'static str) {
                match self { $(Func::$f => ($fmi2, $fmi3),)* }
            }

            /// Where the function may be called (none: a capability the FMU does not have).
            pub const fn allowed(self) -> &'static [Phase] {
                match self { $(Func::$f => $phases,)* }
            }

            /// The interface the function belongs to (`None`: both).
            pub const fn interface(self) -> Option<Interface> {
                match self { $(Func::$f => $iface,)* }
            }
        }
    };
}

const CS: Option<Interface> = Some(Interface::CoSimulation);
const ME: Option<Interface> = Some(Interface::ModelExchange);

funcs! {
    GetTypesPlatform => "fmi2GetTypesPlatform", "", ANY, None;
    GetVersion => "fmi2GetVersion", "fmi3GetVersion", ANY, None;
    SetDebugLogging => "fmi2SetDebugLogging", "fmi3SetDebugLogging", ANY, None;
    Instantiate => "fmi2Instantiate", "", ANY, None;
    InstantiateModelExchange => "", "fmi3InstantiateModelExchange", ANY, None;
    InstantiateCoSimulation => "", "fmi3InstantiateCoSimulation", ANY, None;
    InstantiateScheduledExecution => "", "fmi3InstantiateScheduledExecution", NEVER, None;
    FreeInstance => "fmi2FreeInstance", "fmi3FreeInstance", ANY, None;
    /// FMI 3.0 passes the experiment to fmi3EnterInitializationMode.
    SetupExperiment => "fmi2SetupExperiment", "fmi3EnterInitializationMode", &[Instantiated], None;
    EnterInitializationMode => "fmi2EnterInitializationMode", "fmi3EnterInitializationMode", &[Instantiated], None;
    ExitInitializationMode => "fmi2ExitInitializationMode", "fmi3ExitInitializationMode", &[InitializationMode], None;
    EnterConfigurationMode => "", "fmi3EnterConfigurationMode", NEVER, None;
    ExitConfigurationMode => "", "fmi3ExitConfigurationMode", NEVER, None;
    Terminate => "fmi2Terminate", "fmi3Terminate", RUNNING, None;
    Reset => "fmi2Reset", "fmi3Reset", ANY, None;
    GetReal => "fmi2GetReal", "fmi3GetFloat64", ANY, None;
    GetInteger => "fmi2GetInteger", "fmi3GetInt32", ANY, None;
    SetReal => "fmi2SetReal", "fmi3SetFloat64", SET, None;
    SetInteger => "fmi2SetInteger", "fmi3SetInt32", SET, None;
    /// Getters of types the FMU has no variables of: every value reference is refused.
    GetBoolean => "fmi2GetBoolean", "fmi3GetBoolean", ANY, None;
    GetString => "fmi2GetString", "fmi3GetString", ANY, None;
    SetBoolean => "fmi2SetBoolean", "fmi3SetBoolean", SET, None;
    SetString => "fmi2SetString", "fmi3SetString", SET, None;
    GetFloat32 => "", "fmi3GetFloat32", ANY, None;
    GetInt8 => "", "fmi3GetInt8", ANY, None;
    GetUInt8 => "", "fmi3GetUInt8", ANY, None;
    GetInt16 => "", "fmi3GetInt16", ANY, None;
    GetUInt16 => "", "fmi3GetUInt16", ANY, None;
    GetUInt32 => "", "fmi3GetUInt32", ANY, None;
    GetInt64 => "", "fmi3GetInt64", ANY, None;
    GetUInt64 => "", "fmi3GetUInt64", ANY, None;
    GetBinary => "", "fmi3GetBinary", ANY, None;
    GetClock => "", "fmi3GetClock", ANY, None;
    SetFloat32 => "", "fmi3SetFloat32", SET, None;
    SetInt8 => "", "fmi3SetInt8", SET, None;
    SetUInt8 => "", "fmi3SetUInt8", SET, None;
    SetInt16 => "", "fmi3SetInt16", SET, None;
    SetUInt16 => "", "fmi3SetUInt16", SET, None;
    SetUInt32 => "", "fmi3SetUInt32", SET, None;
    SetInt64 => "", "fmi3SetInt64", SET, None;
    SetUInt64 => "", "fmi3SetUInt64", SET, None;
    SetBinary => "", "fmi3SetBinary", SET, None;
    SetClock => "", "fmi3SetClock", SET, None;
    GetNumberOfVariableDependencies => "", "fmi3GetNumberOfVariableDependencies", NEVER, None;
    GetVariableDependencies => "", "fmi3GetVariableDependencies", NEVER, None;
    GetFMUState => "fmi2GetFMUstate", "fmi3GetFMUState", ANY, None;
    SetFMUState => "fmi2SetFMUstate", "fmi3SetFMUState", ANY, None;
    FreeFMUState => "fmi2FreeFMUstate", "fmi3FreeFMUState", ANY, None;
    SerializedFMUStateSize => "fmi2SerializedFMUstateSize", "fmi3SerializedFMUStateSize", ANY, None;
    SerializeFMUState => "fmi2SerializeFMUstate", "fmi3SerializeFMUState", ANY, None;
    DeserializeFMUState => "fmi2DeSerializeFMUstate", "fmi3DeserializeFMUState", ANY, None;
    /// The phases depend on the interface: [`Func::allowed_in`].
    GetDirectionalDerivative => "fmi2GetDirectionalDerivative", "fmi3GetDirectionalDerivative", ME_READ, None;
    GetAdjointDerivative => "", "fmi3GetAdjointDerivative", ME_READ, None;
    GetIntervalDecimal => "", "fmi3GetIntervalDecimal", NEVER, None;
    GetIntervalFraction => "", "fmi3GetIntervalFraction", NEVER, None;
    GetShiftDecimal => "", "fmi3GetShiftDecimal", NEVER, None;
    GetShiftFraction => "", "fmi3GetShiftFraction", NEVER, None;
    SetIntervalDecimal => "", "fmi3SetIntervalDecimal", NEVER, None;
    SetIntervalFraction => "", "fmi3SetIntervalFraction", NEVER, None;
    SetShiftDecimal => "", "fmi3SetShiftDecimal", NEVER, None;
    SetShiftFraction => "", "fmi3SetShiftFraction", NEVER, None;
    /// Event mode (Model Exchange; in Co-Simulation the FMU has none: hasEventMode="false").
    EnterEventMode => "fmi2EnterEventMode", "fmi3EnterEventMode", ME_RUNNING, ME;
    NewDiscreteStates => "fmi2NewDiscreteStates", "fmi3UpdateDiscreteStates", &[EventMode], ME;
    EvaluateDiscreteStates => "", "fmi3EvaluateDiscreteStates", &[EventMode], ME;
    EnterContinuousTimeMode => "fmi2EnterContinuousTimeMode", "fmi3EnterContinuousTimeMode", &[EventMode], ME;
    CompletedIntegratorStep => "fmi2CompletedIntegratorStep", "fmi3CompletedIntegratorStep", &[ContinuousTimeMode], ME;
    SetTime => "fmi2SetTime", "fmi3SetTime", ME_RUNNING, ME;
    SetContinuousStates => "fmi2SetContinuousStates", "fmi3SetContinuousStates", &[ContinuousTimeMode], ME;
    GetDerivatives => "fmi2GetDerivatives", "fmi3GetContinuousStateDerivatives", ME_READ, ME;
    GetEventIndicators => "fmi2GetEventIndicators", "fmi3GetEventIndicators", ME_READ, ME;
    GetContinuousStates => "fmi2GetContinuousStates", "fmi3GetContinuousStates", ME_READ, ME;
    GetNominalsOfContinuousStates => "fmi2GetNominalsOfContinuousStates", "fmi3GetNominalsOfContinuousStates", ME_NOMINALS, ME;
    GetNumberOfEventIndicators => "", "fmi3GetNumberOfEventIndicators", ANY, ME;
    GetNumberOfContinuousStates => "", "fmi3GetNumberOfContinuousStates", ANY, ME;
    /// Co-Simulation.
    DoStep => "fmi2DoStep", "fmi3DoStep", &[StepComplete], CS;
    EnterStepMode => "", "fmi3EnterStepMode", NEVER, CS;
    CancelStep => "fmi2CancelStep", "", NEVER, CS;
    SetRealInputDerivatives => "fmi2SetRealInputDerivatives", "", NEVER, CS;
    GetOutputDerivatives => "fmi2GetRealOutputDerivatives", "fmi3GetOutputDerivatives", NEVER, CS;
    GetStatus => "fmi2GetStatus", "", NEVER, CS;
    GetRealStatus => "fmi2GetRealStatus", "", CS_DONE, CS;
    GetIntegerStatus => "fmi2GetIntegerStatus", "", NEVER, CS;
    GetBooleanStatus => "fmi2GetBooleanStatus", "", CS_DONE, CS;
    GetStringStatus => "fmi2GetStringStatus", "", NEVER, CS;
    /// Scheduled Execution (FMI 3.0): not provided.
    ActivateModelPartition => "", "fmi3ActivateModelPartition", NEVER, None;
}

impl Func {
    /// The C name in `version` (for the few FMI 3.0-only rows asked in FMI 2.0 terms, the FMI 3.0
    /// name, and vice versa).
    pub fn name(self, version: Version) -> &'static str {
        match (version, self.c_names()) {
            (Version::Fmi2, (n, m)) | (Version::Fmi3, (m, n)) => {
                if n.is_empty() {
                    m
                } else {
                    n
                }
            }
        }
    }

    /// The phases in which an instance of `interface` accepts the function.
    pub fn allowed_in(self, interface: Interface) -> &'static [Phase] {
        match (self, interface) {
            (Func::GetDirectionalDerivative | Func::GetAdjointDerivative, Interface::CoSimulation) => {
                &[InitializationMode, StepComplete, Terminated]
            }
            _ => self.allowed(),
        }
    }

    /// The C symbols the library exports for `version`.
    pub fn exported(version: Version) -> impl Iterator<Item = &'static str> {
        Func::ALL
            .iter()
            .map(move |f| match version {
                Version::Fmi2 => f.c_names().0,
                Version::Fmi3 => f.c_names().1,
            })
            .filter(|n| !n.is_empty())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_names_44_fmi2_and_every_fmi3_function_once() {
        let v2: Vec<_> = Func::exported(Version::Fmi2).collect();
        let v3: Vec<_> = Func::exported(Version::Fmi3).collect();
        assert_eq!(v2.len(), 44, "34 Co-Simulation + 10 Model Exchange");
        assert!(v2.iter().all(|n| n.starts_with("fmi2")) && v3.iter().all(|n| n.starts_with("fmi3")));
        let mut u3 = v3.clone();
        u3.sort();
        u3.dedup();
        // fmi3EnterInitializationMode is the row of both SetupExperiment and EnterInitializationMode
        assert_eq!(u3.len(), v3.len() - 1);
        assert_eq!(u3.len(), 75, "the functions of fmi3Functions.h");
    }
}
