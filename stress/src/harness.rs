//! A minimal importer on top of [`Api`]: a logger callback that collects messages per
//! instance, value references by name, and a small safe-ish wrapper around one instance.

use c3p_fmu::fmi2::types::*;
use c3p_fmu::variables::{table, Causality, Type};
use c3p_loader::fmi2::Api;
use std::ffi::{CStr, CString};
use std::os::raw::{c_char, c_void};
use std::sync::Mutex;

/// One collected log message.
#[derive(Clone, Debug)]
pub struct Message {
    pub status: fmi2Status,
    pub category: String,
    pub text: String,
}

/// What the logger callback collects for one instance (the component environment points here).
#[derive(Default)]
pub struct LogSink {
    inner: Mutex<LogInner>,
}

#[derive(Default)]
struct LogInner {
    /// Messages not yet taken by [`LogSink::take`] (bounded).
    pending: Vec<Message>,
    dropped: u64,
    total: u64,
    by_status: [u64; 6],
    /// Calls whose format argument was not the constant "%s" (the message would be a format).
    bad_format: u64,
}

const MAX_PENDING: usize = 256;

impl LogSink {
    pub fn new() -> Box<LogSink> {
        Box::default()
    }

    /// Messages since the last call.
    pub fn take(&self) -> Vec<Message> {
        std::mem::take(&mut self.inner.lock().unwrap().pending)
    }

    pub fn total(&self) -> u64 {
        self.inner.lock().unwrap().total
    }

    pub fn by_status(&self) -> [u64; 6] {
        self.inner.lock().unwrap().by_status
    }

    pub fn bad_format(&self) -> u64 {
        self.inner.lock().unwrap().bad_format
    }

    fn push(&self, m: Message, bad_format: bool) {
        let mut g = self.inner.lock().unwrap();
        g.total += 1;
        if (0..6).contains(&m.status) {
            g.by_status[m.status as usize] += 1;
        }
        if bad_format {
            g.bad_format += 1;
        }
        if g.pending.len() < MAX_PENDING {
            g.pending.push(m);
        } else {
            g.dropped += 1;
        }
    }
}

unsafe fn opt_str(p: *const c_char) -> String {
    if p.is_null() {
        String::new()
    } else {
        CStr::from_ptr(p).to_string_lossy().into_owned()
    }
}

/// The logger, declared with the one variadic argument the FMU passes ("%s", text). On the
/// x86-64 System V ABI a variadic caller passes the first six integer arguments in the same
/// registers as a non-variadic call, so this definition reads them correctly; for a message
/// whose format is not exactly "%s" the sixth argument is not read (and counted as a finding).
unsafe extern "C" fn log_callback(
    env: fmi2ComponentEnvironment,
    instance: fmi2String,
    status: fmi2Status,
    category: fmi2String,
    format: fmi2String,
    arg: *const c_char,
) {
    if env.is_null() {
        return;
    }
    let sink = &*(env as *const LogSink);
    let fmt = opt_str(format);
    let bad = fmt != "%s";
    let text = if bad { fmt } else { opt_str(arg) };
    let _ = instance;
    sink.push(Message { status, category: opt_str(category), text }, bad);
}

/// Whether [`callbacks`] installs a logger on this platform (only where the variadic call can
/// be received by the non-variadic definition above).
pub const LOGGER_INSTALLED: bool = cfg!(all(target_arch = "x86_64", unix));

/// A logger that reads the one `"%s"` argument the FMU passes, as the variadic
/// `fmi2CallbackLogger` (x86-64 SysV: the variadic call passes the six arguments in the
/// registers this non-variadic definition reads; elsewhere: no logger).
pub type FixedLogger =
    unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, *const c_char);

pub fn as_variadic_logger(f: FixedLogger) -> fmi2CallbackLogger {
    #[cfg(all(target_arch = "x86_64", unix))]
    // SAFETY: see above: the same registers on x86-64 SysV.
    return Some(unsafe {
        std::mem::transmute::<
            FixedLogger,
            unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...),
        >(f)
    });
    #[cfg(not(all(target_arch = "x86_64", unix)))]
    {
        let _ = f;
        None
    }
}

/// The callback table handed to fmi2Instantiate, logging into `sink`.
pub fn callbacks(sink: &LogSink) -> fmi2CallbackFunctions {
    fmi2CallbackFunctions {
        logger: as_variadic_logger(log_callback),
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: sink as *const LogSink as *mut c_void,
    }
}

/// Value reference of a variable by name (panics on an unknown name: a bug in this crate).
pub fn vr(name: &str) -> u32 {
    table().iter().find(|v| v.name == name).unwrap_or_else(|| panic!("no variable {name}")).vr
}

pub fn vrs(names: &[&str]) -> Vec<u32> {
    names.iter().map(|n| vr(n)).collect()
}

/// Value references of all Real variables with the given causality.
pub fn real_vrs(c: Causality) -> Vec<u32> {
    table().iter().filter(|v| v.ty == Type::Real && v.causality == c).map(|v| v.vr).collect()
}

pub fn guid() -> CString {
    CString::new(c3p_fmu::guid()).unwrap()
}

pub fn status_name(s: fmi2Status) -> &'static str {
    match s {
        FMI2_OK => "OK",
        FMI2_WARNING => "Warning",
        FMI2_DISCARD => "Discard",
        FMI2_ERROR => "Error",
        FMI2_FATAL => "Fatal",
        FMI2_PENDING => "Pending",
        _ => "invalid",
    }
}

/// One instance with its log sink; freed on drop.
pub struct Fmu {
    pub api: Api,
    pub c: fmi2Component,
    pub log: Box<LogSink>,
    _cb: Box<fmi2CallbackFunctions>,
}

// SAFETY: an instance is used by one thread at a time (it is moved, never shared).
unsafe impl Send for Fmu {}

impl Fmu {
    /// Instantiates a co-simulation instance; None if the FMU refuses.
    pub fn new(api: Api, name: &str, logging_on: bool) -> Option<Fmu> {
        let log = LogSink::new();
        let cb = Box::new(callbacks(&log));
        let n = CString::new(name).unwrap();
        let g = guid();
        // SAFETY: valid strings and callback table that outlive the instance.
        let c = unsafe {
            (api.instantiate)(
                n.as_ptr(),
                FMI2_CO_SIMULATION,
                g.as_ptr(),
                c"file:///tmp".as_ptr(),
                &*cb,
                FMI2_FALSE,
                logging_on as i32,
            )
        };
        if c.is_null() {
            return None;
        }
        Some(Fmu { api, c, log, _cb: cb })
    }

    pub fn setup(&mut self, start: f64, stop: Option<f64>) -> fmi2Status {
        unsafe {
            (self.api.setup_experiment)(self.c, FMI2_FALSE, 0.0, start, stop.is_some() as i32, stop.unwrap_or(0.0))
        }
    }
    pub fn enter_init(&mut self) -> fmi2Status {
        unsafe { (self.api.enter_initialization_mode)(self.c) }
    }
    pub fn exit_init(&mut self) -> fmi2Status {
        unsafe { (self.api.exit_initialization_mode)(self.c) }
    }
    pub fn terminate(&mut self) -> fmi2Status {
        unsafe { (self.api.terminate)(self.c) }
    }
    pub fn reset(&mut self) -> fmi2Status {
        unsafe { (self.api.reset)(self.c) }
    }
    pub fn set_real(&mut self, vrs: &[u32], vals: &[f64]) -> fmi2Status {
        assert_eq!(vrs.len(), vals.len());
        unsafe { (self.api.set_real)(self.c, vrs.as_ptr(), vrs.len(), vals.as_ptr()) }
    }
    pub fn set_integer(&mut self, vrs: &[u32], vals: &[i32]) -> fmi2Status {
        assert_eq!(vrs.len(), vals.len());
        unsafe { (self.api.set_integer)(self.c, vrs.as_ptr(), vrs.len(), vals.as_ptr()) }
    }
    pub fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> fmi2Status {
        assert_eq!(vrs.len(), out.len());
        unsafe { (self.api.get_real)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) }
    }
    pub fn get_reals(&mut self, vrs: &[u32]) -> (fmi2Status, Vec<f64>) {
        let mut out = vec![f64::NAN; vrs.len()];
        let s = self.get_real(vrs, &mut out);
        (s, out)
    }
    pub fn do_step(&mut self, t: f64, h: f64) -> fmi2Status {
        unsafe { (self.api.do_step)(self.c, t, h, FMI2_TRUE) }
    }
    pub fn last_successful_time(&mut self) -> (fmi2Status, f64) {
        let mut v = f64::NAN;
        let s = unsafe { (self.api.get_real_status)(self.c, FMI2_LAST_SUCCESSFUL_TIME, &mut v) };
        (s, v)
    }
    pub fn get_state(&mut self, st: &mut fmi2FMUstate) -> fmi2Status {
        unsafe { (self.api.get_fmu_state)(self.c, st) }
    }
    pub fn set_state(&mut self, st: fmi2FMUstate) -> fmi2Status {
        unsafe { (self.api.set_fmu_state)(self.c, st) }
    }
    pub fn free_state(&mut self, st: &mut fmi2FMUstate) -> fmi2Status {
        unsafe { (self.api.free_fmu_state)(self.c, st) }
    }
    /// Serializes a state: (status of size query, status of serialize, bytes).
    pub fn serialize(&mut self, st: fmi2FMUstate) -> Result<Vec<u8>, fmi2Status> {
        let mut n = 0usize;
        let s = unsafe { (self.api.serialized_fmu_state_size)(self.c, st, &mut n) };
        if s != FMI2_OK {
            return Err(s);
        }
        let mut buf = vec![0u8; n];
        let s = unsafe { (self.api.serialize_fmu_state)(self.c, st, buf.as_mut_ptr() as *mut fmi2Byte, n) };
        if s != FMI2_OK {
            return Err(s);
        }
        Ok(buf)
    }
    pub fn deserialize(&mut self, bytes: &[u8], st: &mut fmi2FMUstate) -> fmi2Status {
        unsafe { (self.api.de_serialize_fmu_state)(self.c, bytes.as_ptr() as *const fmi2Byte, bytes.len(), st) }
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        // SAFETY: `c` came from fmi2Instantiate and is freed once.
        unsafe { (self.api.free_instance)(self.c) };
    }
}

/// Degrees to radians.
pub fn deg(x: f64) -> f64 {
    x.to_radians()
}
