//! Loads a CasADi-generated shared object (built by the bench with `gcc -O3 -fPIC -shared`) with
//! dlopen and calls its functions through CasADi's C calling convention
//! `int f(const double** arg, double** res, casadi_int* iw, double* w, int mem)`.
//! Plain `dlopen`/`dlsym` from libc, so the runner crates need no dependencies.

use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::path::Path;

extern "C" {
    fn dlopen(filename: *const c_char, flag: c_int) -> *mut c_void;
    fn dlsym(handle: *mut c_void, symbol: *const c_char) -> *mut c_void;
    fn dlerror() -> *const c_char;
}
const RTLD_NOW: c_int = 2;
const RTLD_LOCAL: c_int = 0;

type EvalFn = unsafe extern "C" fn(*const *const f64, *const *mut f64, *mut i64, *mut f64, c_int) -> c_int;
type WorkFn = unsafe extern "C" fn(*mut i64, *mut i64, *mut i64, *mut i64) -> c_int;
type IntSizeFn = unsafe extern "C" fn() -> c_int;

pub struct Library {
    handle: *mut c_void,
}

/// One CasADi function with its work arrays.
pub struct CasadiFn {
    eval: EvalFn,
    iw: Vec<i64>,
    w: Vec<f64>,
    n_arg: usize,
    n_res: usize,
}

fn last_error() -> String {
    // SAFETY: dlerror returns NULL or a valid C string owned by libc.
    unsafe {
        let e = dlerror();
        if e.is_null() {
            "unknown dl error".into()
        } else {
            CStr::from_ptr(e).to_string_lossy().into_owned()
        }
    }
}

impl Library {
    pub fn open(path: &Path) -> Result<Library, String> {
        let c = CString::new(path.to_string_lossy().as_bytes()).map_err(|e| e.to_string())?;
        // SAFETY: valid NUL-terminated path; the library is CasADi-generated C with no
        // initialisers of its own.
        let handle = unsafe { dlopen(c.as_ptr(), RTLD_NOW | RTLD_LOCAL) };
        if handle.is_null() {
            return Err(format!("dlopen {}: {}", path.display(), last_error()));
        }
        let lib = Library { handle };
        let size: IntSizeFn = unsafe { std::mem::transmute(lib.sym("c3p_casadi_casadi_int_size")?) };
        // SAFETY: the symbol has this signature in every CasADi-generated file.
        let n = unsafe { size() };
        if n != 8 {
            return Err(format!("casadi_int is {n} bytes, the harness expects 8"));
        }
        Ok(lib)
    }

    fn sym(&self, name: &str) -> Result<*mut c_void, String> {
        let c = CString::new(name).unwrap();
        // SAFETY: handle is a live dlopen handle, c a valid C string.
        let p = unsafe { dlsym(self.handle, c.as_ptr()) };
        if p.is_null() {
            Err(format!("dlsym {name}: {}", last_error()))
        } else {
            Ok(p)
        }
    }

    /// The function `name` (e.g. "c3p_rhs"); `n_arg`/`n_res` are the numbers of inputs and
    /// outputs the caller will pass, checked against the function's work sizes.
    pub fn function(&self, name: &str, n_arg: usize, n_res: usize) -> Result<CasadiFn, String> {
        // SAFETY: CasADi codegen exports `<name>` and `<name>_work` with these signatures.
        let eval: EvalFn = unsafe { std::mem::transmute(self.sym(name)?) };
        let work: WorkFn = unsafe { std::mem::transmute(self.sym(&format!("{name}_work"))?) };
        let (mut sa, mut sr, mut siw, mut sw) = (0i64, 0i64, 0i64, 0i64);
        // SAFETY: four valid out-pointers.
        let rc = unsafe { work(&mut sa, &mut sr, &mut siw, &mut sw) };
        if rc != 0 {
            return Err(format!("{name}_work returned {rc}"));
        }
        if sa as usize != n_arg || sr as usize != n_res {
            return Err(format!("{name}: wants {sa} arg / {sr} res slots, harness passes {n_arg}/{n_res}"));
        }
        Ok(CasadiFn { eval, iw: vec![0; siw.max(1) as usize], w: vec![0.0; sw.max(1) as usize], n_arg, n_res })
    }
}

impl CasadiFn {
    /// Evaluates with the given input and output buffers (dense, column-major as CasADi stores
    /// them). `A`/`R` must be the numbers of inputs/outputs given to [`Library::function`].
    #[inline]
    pub fn call<const A: usize, const R: usize>(&mut self, args: &[*const f64; A], res: &[*mut f64; R]) {
        debug_assert!(A == self.n_arg && R == self.n_res);
        // SAFETY: every pointer points to a live buffer of the size the function's sparsity
        // requires (the caller's array types), the pointer arrays have exactly the slots
        // `_work` asked for, iw/w are as large as it said.
        let rc = unsafe { (self.eval)(args.as_ptr(), res.as_ptr(), self.iw.as_mut_ptr(), self.w.as_mut_ptr(), 0) };
        debug_assert_eq!(rc, 0);
    }
}
