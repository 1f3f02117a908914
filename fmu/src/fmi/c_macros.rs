//! The C functions that both FMI versions export with the same shape, written once: each
//! macro takes a version's names and pointer types and expands to its `extern "C"` functions
//! over the shared code of [`crate::fmi::c_layer`]. `ffi/` (FMI 2.0) and `fmi3/` (FMI 3.0) invoke
//! them with their names (after the Reference-FMUs, which build both versions from one source).

/// `name(instance) -> status`, calling one `Instance` method under the version's guard.
macro_rules! instance_fns {
    ($guard:ident, $inst:ty, $status:ty; $($name:ident => $func:ident, $method:ident;)*) => {
        $(
            #[no_mangle]
            pub unsafe extern "C" fn $name(c: $inst) -> $status {
                $guard(c, $crate::fmi::func::Func::$func, |i| i.$method())
            }
        )*
    };
}

/// The six FMU-state functions on the version's pointer types (names in the version's
/// spelling, `fmi2GetFMUstate` / `fmi3GetFMUState`).
macro_rules! fmu_state_fns {
    ($guard:ident, $inst:ty, $status:ty, $state:ty, $byte:ty;
     $get:ident, $set:ident, $free:ident, $size:ident, $serialize:ident, $deserialize:ident) => {
        /// The handle behind a state pointer's target, as a number (0: NULL).
        unsafe fn state_slot<'a>(p: *mut $state) -> &'a mut usize {
            // SAFETY: the state type is a pointer, which has the size and alignment of usize.
            &mut *(p as *mut usize)
        }

        #[no_mangle]
        pub unsafe extern "C" fn $get(c: $inst, state: *mut $state) -> $status {
            $guard(c, $crate::fmi::func::Func::GetFMUState, |inst| {
                if state.is_null() {
                    return $crate::fmi::c_layer::null_arg(inst, stringify!($get), "FMUstate");
                }
                $crate::fmi::c_layer::get_state(inst, state_slot(state))
            })
        }

        #[no_mangle]
        pub unsafe extern "C" fn $set(c: $inst, state: $state) -> $status {
            $guard(c, $crate::fmi::func::Func::SetFMUState, |inst| {
                $crate::fmi::c_layer::set_state(inst, state as usize)
            })
        }

        #[no_mangle]
        pub unsafe extern "C" fn $free(c: $inst, state: *mut $state) -> $status {
            $guard(c, $crate::fmi::func::Func::FreeFMUState, |inst| {
                if state.is_null() {
                    return $crate::fmi::c_layer::null_arg(inst, stringify!($free), "FMUstate");
                }
                $crate::fmi::c_layer::free_state(inst, state_slot(state))
            })
        }

        #[no_mangle]
        pub unsafe extern "C" fn $size(c: $inst, state: $state, size: *mut usize) -> $status {
            $guard(c, $crate::fmi::func::Func::SerializedFMUStateSize, |inst| {
                if size.is_null() {
                    return $crate::fmi::c_layer::null_arg(inst, stringify!($size), "size");
                }
                $crate::fmi::c_layer::serialized_size(inst, state as usize, &mut *size)
            })
        }

        #[no_mangle]
        pub unsafe extern "C" fn $serialize(c: $inst, state: $state, bytes: *mut $byte, size: usize) -> $status {
            $guard(c, $crate::fmi::func::Func::SerializeFMUState, |inst| {
                $crate::fmi::c_layer::serialize(inst, state as usize, bytes as *mut u8, size)
            })
        }

        #[no_mangle]
        pub unsafe extern "C" fn $deserialize(
            c: $inst,
            bytes: *const $byte,
            size: usize,
            state: *mut $state,
        ) -> $status {
            $guard(c, $crate::fmi::func::Func::DeserializeFMUState, |inst| {
                if state.is_null() {
                    return $crate::fmi::c_layer::null_arg(inst, stringify!($deserialize), "FMUstate");
                }
                let Some(bytes) = $crate::fmi::c_layer::slice(bytes as *const u8, size) else {
                    return $crate::fmi::c_layer::null_arg(inst, stringify!($deserialize), "serializedState");
                };
                $crate::fmi::c_layer::deserialize(inst, bytes, state_slot(state))
            })
        }
    };
}

/// `CompletedIntegratorStep(instance, noSetFMUStatePriorToCurrentPoint, *enterEventMode,
/// *terminateSimulation)` with the version's boolean type.
macro_rules! completed_integrator_step_fn {
    ($guard:ident, $inst:ty, $status:ty, $boolean:ty, $name:ident, $to_c:expr) => {
        #[no_mangle]
        pub unsafe extern "C" fn $name(
            c: $inst,
            _noSetFMUStatePriorToCurrentPoint: $boolean,
            enterEventMode: *mut $boolean,
            terminateSimulation: *mut $boolean,
        ) -> $status {
            let f = stringify!($name);
            $guard(c, $crate::fmi::func::Func::CompletedIntegratorStep, |i| {
                if enterEventMode.is_null() {
                    return $crate::fmi::c_layer::null_arg(i, f, "enterEventMode");
                }
                if terminateSimulation.is_null() {
                    return $crate::fmi::c_layer::null_arg(i, f, "terminateSimulation");
                }
                match i.completed_integrator_step() {
                    Ok((event, terminate)) => {
                        *enterEventMode = $to_c(event);
                        *terminateSimulation = $to_c(terminate);
                        $crate::fmi::func::Status::Ok
                    }
                    Err(s) => s,
                }
            })
        }
    };
}
