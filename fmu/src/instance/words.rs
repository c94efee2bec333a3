//! The functions an instance's messages name, in the words of its API: an
//! FMI 2.0 instance says `fmi2SetReal`, an FMI 3.0 instance `fmi3SetFloat64`
//! for the same operation, so every message is written once, in the right
//! words, and never rewritten.

use super::{Api, Interface};

/// An operation of the instance that a message names (its own or one it
/// points the importer to).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Call {
    /// fmi2Instantiate; fmi3InstantiateCoSimulation or …ModelExchange.
    Instantiate,
    /// fmi2SetDebugLogging, fmi3SetDebugLogging.
    SetDebugLogging,
    /// fmi2SetupExperiment; FMI 3.0 takes its arguments at fmi3EnterInitializationMode.
    SetupExperiment,
    /// fmi2ExitInitializationMode, fmi3ExitInitializationMode.
    ExitInitializationMode,
    /// fmi2Terminate, fmi3Terminate.
    Terminate,
    /// fmi2Reset, fmi3Reset.
    Reset,
    /// fmi2FreeInstance, fmi3FreeInstance.
    FreeInstance,
    /// fmi2GetReal, fmi3GetFloat64.
    GetReal,
    /// fmi2GetInteger, fmi3GetInt32.
    GetInteger,
    /// fmi2GetBoolean, fmi3GetBoolean.
    GetBoolean,
    /// fmi2SetReal, fmi3SetFloat64.
    SetReal,
    /// fmi2SetInteger, fmi3SetInt32.
    SetInteger,
    /// fmi2SetBoolean, fmi3SetBoolean.
    SetBoolean,
    /// fmi2DoStep, fmi3DoStep.
    DoStep,
    /// fmi2GetRealOutputDerivatives, fmi3GetOutputDerivatives.
    GetRealOutputDerivatives,
    /// fmi2SetRealInputDerivatives; FMI 3.0 sets the der(…) variables with fmi3SetFloat64.
    SetRealInputDerivatives,
    /// fmi2GetDirectionalDerivative, fmi3GetDirectionalDerivative.
    GetDirectionalDerivative,
    /// fmi2SetTime, fmi3SetTime.
    SetTime,
    /// fmi2SetContinuousStates, fmi3SetContinuousStates.
    SetContinuousStates,
    /// fmi2GetContinuousStates, fmi3GetContinuousStates.
    GetContinuousStates,
    /// fmi2GetDerivatives, fmi3GetContinuousStateDerivatives.
    GetDerivatives,
    /// fmi2GetNominalsOfContinuousStates, fmi3GetNominalsOfContinuousStates.
    GetNominalsOfContinuousStates,
    /// fmi2EnterEventMode, fmi3EnterEventMode.
    EnterEventMode,
    /// fmi2SetFMUstate, fmi3SetFMUState.
    SetFmuState,
    /// fmi2FreeFMUstate, fmi3FreeFMUState.
    FreeFmuState,
}

impl Call {
    /// Every operation, for the tests of the vocabulary.
    pub const ALL: [Call; 25] = [
        Call::Instantiate,
        Call::SetDebugLogging,
        Call::SetupExperiment,
        Call::ExitInitializationMode,
        Call::Terminate,
        Call::Reset,
        Call::FreeInstance,
        Call::GetReal,
        Call::GetInteger,
        Call::GetBoolean,
        Call::SetReal,
        Call::SetInteger,
        Call::SetBoolean,
        Call::DoStep,
        Call::GetRealOutputDerivatives,
        Call::SetRealInputDerivatives,
        Call::GetDirectionalDerivative,
        Call::SetTime,
        Call::SetContinuousStates,
        Call::GetContinuousStates,
        Call::GetDerivatives,
        Call::GetNominalsOfContinuousStates,
        Call::EnterEventMode,
        Call::SetFmuState,
        Call::FreeFmuState,
    ];
}

impl Api {
    /// The name `api` gives `call` (an instance of `interface`).
    pub fn name(self, call: Call, interface: Interface) -> &'static str {
        use Call::*;
        match self {
            Api::Fmi2 => match call {
                Instantiate => "fmi2Instantiate",
                SetDebugLogging => "fmi2SetDebugLogging",
                SetupExperiment => "fmi2SetupExperiment",
                ExitInitializationMode => "fmi2ExitInitializationMode",
                Terminate => "fmi2Terminate",
                Reset => "fmi2Reset",
                FreeInstance => "fmi2FreeInstance",
                GetReal => "fmi2GetReal",
                GetInteger => "fmi2GetInteger",
                GetBoolean => "fmi2GetBoolean",
                SetReal => "fmi2SetReal",
                SetInteger => "fmi2SetInteger",
                SetBoolean => "fmi2SetBoolean",
                DoStep => "fmi2DoStep",
                GetRealOutputDerivatives => "fmi2GetRealOutputDerivatives",
                SetRealInputDerivatives => "fmi2SetRealInputDerivatives",
                GetDirectionalDerivative => "fmi2GetDirectionalDerivative",
                SetTime => "fmi2SetTime",
                SetContinuousStates => "fmi2SetContinuousStates",
                GetContinuousStates => "fmi2GetContinuousStates",
                GetDerivatives => "fmi2GetDerivatives",
                GetNominalsOfContinuousStates => "fmi2GetNominalsOfContinuousStates",
                EnterEventMode => "fmi2EnterEventMode",
                SetFmuState => "fmi2SetFMUstate",
                FreeFmuState => "fmi2FreeFMUstate",
            },
            Api::Fmi3 => match call {
                Instantiate => match interface {
                    Interface::CoSimulation => "fmi3InstantiateCoSimulation",
                    Interface::ModelExchange => "fmi3InstantiateModelExchange",
                },
                SetDebugLogging => "fmi3SetDebugLogging",
                SetupExperiment => "fmi3EnterInitializationMode",
                ExitInitializationMode => "fmi3ExitInitializationMode",
                Terminate => "fmi3Terminate",
                Reset => "fmi3Reset",
                FreeInstance => "fmi3FreeInstance",
                GetReal => "fmi3GetFloat64",
                GetInteger => "fmi3GetInt32",
                GetBoolean => "fmi3GetBoolean",
                SetReal => "fmi3SetFloat64",
                SetInteger => "fmi3SetInt32",
                SetBoolean => "fmi3SetBoolean",
                DoStep => "fmi3DoStep",
                GetRealOutputDerivatives => "fmi3GetOutputDerivatives",
                SetRealInputDerivatives => "fmi3SetFloat64 (der(…))",
                GetDirectionalDerivative => "fmi3GetDirectionalDerivative",
                SetTime => "fmi3SetTime",
                SetContinuousStates => "fmi3SetContinuousStates",
                GetContinuousStates => "fmi3GetContinuousStates",
                GetDerivatives => "fmi3GetContinuousStateDerivatives",
                GetNominalsOfContinuousStates => "fmi3GetNominalsOfContinuousStates",
                EnterEventMode => "fmi3EnterEventMode",
                SetFmuState => "fmi3SetFMUState",
                FreeFmuState => "fmi3FreeFMUState",
            },
        }
    }

    /// What `api` calls a stored state (`FMUstate`, `FMUState`).
    pub fn state_word(self) -> &'static str {
        match self {
            Api::Fmi2 => "FMUstate",
            Api::Fmi3 => "FMUState",
        }
    }

    /// What `api` calls the argument that locates the FMU's resources.
    pub fn resources_word(self) -> &'static str {
        match self {
            Api::Fmi2 => "fmuResourceLocation",
            Api::Fmi3 => "resourcePath",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fmu_schema::api::{EXPORTED, EXPORTED3};

    #[test]
    fn every_name_is_an_exported_function_of_its_own_api() {
        for call in Call::ALL {
            for interface in [Interface::CoSimulation, Interface::ModelExchange] {
                let two = Api::Fmi2.name(call, interface);
                assert!(EXPORTED.contains(&two), "{call:?}: {two} is not an FMI 2.0 function");
                let three = Api::Fmi3.name(call, interface);
                let function = three.split(' ').next().unwrap_or(three);
                assert!(
                    EXPORTED3.contains(&function),
                    "{call:?}: {three} is not an FMI 3.0 function"
                );
            }
        }
        assert_eq!(
            Api::Fmi3.name(Call::Instantiate, Interface::ModelExchange),
            "fmi3InstantiateModelExchange"
        );
    }
}
