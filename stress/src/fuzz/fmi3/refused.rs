//! The FMI 3.0 side's fixtures: the log callback that collects an instance's messages, and the
//! table of FMI 3.0-only calls that must be refused whatever the state.

use c3p_fmu::fmi3::types::*;
use c3p_loader::fmi3::Api3;
use std::sync::Mutex;

/// The fmi3 log callback's messages: (status, category, text), for the instance whose
/// environment is this sink.
#[derive(Default)]
pub(super) struct Log3(pub(super) Mutex<Vec<(fmi3Status, String, String)>>);

pub(super) unsafe extern "C" fn log_message(
    env: fmi3InstanceEnvironment,
    status: fmi3Status,
    category: fmi3String,
    message: fmi3String,
) {
    // SAFETY: `env` is the `Log3` the driver passed at instantiation (it outlives the instance);
    // the strings are NUL-terminated for the duration of the call.
    let sink = &*(env as *const Log3);
    let text = |p: fmi3String| {
        if p.is_null() {
            String::new()
        } else {
            std::ffi::CStr::from_ptr(p).to_string_lossy().into_owned()
        }
    };
    sink.0.lock().unwrap().push((status, text(category), text(message)));
}

/// FMI 3.0-only calls that must be refused whatever the state (name, call).
pub(super) type Refused = (&'static str, fn(&Api3, fmi3Instance, &[u32]) -> fmi3Status);

// SAFETY (every entry): valid pointers to temporaries that outlive the call, counts that match.
#[rustfmt::skip]
pub(super) const REFUSED: &[Refused] = &[
    ("fmi3EnterConfigurationMode", |a, c, _| unsafe { (a.enter_configuration_mode)(c) }),
    ("fmi3ExitConfigurationMode", |a, c, _| unsafe { (a.exit_configuration_mode)(c) }),
    ("fmi3EnterStepMode", |a, c, _| unsafe { (a.enter_step_mode)(c) }),
    ("fmi3GetBoolean", |a, c, v| unsafe { (a.get_boolean)(c, v.as_ptr(), v.len(), [false; 64].as_mut_ptr(), v.len().min(64)) }),
    ("fmi3SetUInt8", |a, c, v| unsafe { (a.set_uint8)(c, v.as_ptr(), v.len(), [0u8; 64].as_ptr(), v.len().min(64)) }),
    ("fmi3GetInt64", |a, c, v| unsafe { (a.get_int64)(c, v.as_ptr(), v.len(), [0i64; 64].as_mut_ptr(), v.len().min(64)) }),
    ("fmi3SetFloat32", |a, c, v| unsafe { (a.set_float32)(c, v.as_ptr(), v.len(), [0f32; 64].as_ptr(), v.len().min(64)) }),
    ("fmi3GetClock", |a, c, v| unsafe { (a.get_clock)(c, v.as_ptr(), v.len().min(64), [false; 64].as_mut_ptr()) }),
    ("fmi3SetIntervalDecimal", |a, c, v| unsafe { (a.set_interval_decimal)(c, v.as_ptr(), v.len().min(64), [0.0; 64].as_ptr()) }),
    ("fmi3GetOutputDerivatives", |a, c, v| unsafe {
        (a.get_output_derivatives)(c, v.as_ptr(), v.len().min(64), [1; 64].as_ptr(), [0.0; 64].as_mut_ptr(), v.len().min(64))
    }),
    ("fmi3GetNumberOfVariableDependencies", |a, c, _| unsafe { (a.get_number_of_variable_dependencies)(c, 1, &mut 0) }),
    ("fmi3ActivateModelPartition", |a, c, _| unsafe { (a.activate_model_partition)(c, 0, 0.0) }),
];
