//! Item 4, counts `nvr` near 2^32 with valid arrays; item 5, stale and foreign handles (freed
//! states and instances, pointers that were never ours).

use super::common::{in_child, initialized, text};
use c3p_fmu::fmi2::types::*;
use c3p_loader::fmi2::Api;
use c3p_stress::harness::Fmu;
use std::os::raw::{c_char, c_void};
use std::ptr::null_mut;

extern "C" {
    fn mmap(addr: *mut c_void, len: usize, prot: i32, flags: i32, fd: i32, off: i64) -> *mut c_void;
    fn munmap(addr: *mut c_void, len: usize) -> i32;
}

/// `n` zeroed elements of lazily mapped memory (pages appear only when touched).
unsafe fn huge<T>(n: usize) -> (*mut T, usize) {
    const PROT_RW: i32 = 3;
    const MAP_PRIVATE_ANON_NORESERVE: i32 = 0x02 | 0x20 | 0x4000;
    let len = n * std::mem::size_of::<T>();
    let p = mmap(null_mut(), len, PROT_RW, MAP_PRIVATE_ANON_NORESERVE, -1, 0);
    assert!(p as isize != -1, "mmap of {len} bytes failed");
    (p as *mut T, len)
}

#[test]
fn counts_near_2_pow_32_with_valid_arrays_do_not_take_the_host_down() {
    if let Err(out) = in_child(module_path!(), "counts_near_2_pow_32_with_valid_arrays_do_not_take_the_host_down") {
        assert!(out.status.success(), "child died ({:?}):\n{}\n{}", out.status, text(&out.stdout), text(&out.stderr));
        assert!(text(&out.stdout).contains("child done"), "{}", text(&out.stdout));
        return;
    }
    let n: usize = (1 << 32) - 1;
    let api = Api::linked();
    let f = initialized(0, &[]);
    unsafe {
        let (vr0, lv) = huge::<u32>(n); // all value reference 0: "mode", an Integer
        let (bad, lb) = huge::<u32>(n);
        *bad = u32::MAX; // the first one unknown, the rest 0
        let (reals, lr) = huge::<f64>(n);
        let (ints, li) = huge::<i32>(n);
        let (ptrs, lp) = huge::<*const c_char>(n);
        for (what, s) in [
            ("fmi2SetReal (wrong type)", (api.set_real)(f.c, vr0, n, reals)),
            ("fmi2SetReal (unknown vr)", (api.set_real)(f.c, bad, n, reals)),
            ("fmi2GetReal (wrong type)", (api.get_real)(f.c, vr0, n, reals)),
            // (fmi2Get/SetInteger of n valid references would do O(n) legitimate work: the
            // contract only rules out allocation in proportion to n.)
            ("fmi2SetBoolean", (api.set_boolean)(f.c, vr0, n, ints)),
            ("fmi2GetBoolean", (api.get_boolean)(f.c, bad, n, ints)),
            ("fmi2GetString", (api.get_string)(f.c, vr0, n, ptrs as *mut fmi2String)),
            ("fmi2SetDebugLogging (NULL entries)", (api.set_debug_logging)(f.c, 1, n, ptrs)),
        ] {
            assert_eq!(s, FMI2_ERROR, "{what}");
        }
        let logged = f.log.total();
        assert!(logged < 200, "{logged} log lines for 8 calls");
        for (p, l) in [(vr0 as *mut c_void, lv), (bad as _, lb), (reals as _, lr), (ints as _, li), (ptrs as _, lp)] {
            munmap(p, l);
        }
    }
    let mut f = f;
    assert_eq!(f.do_step(0.0, 0.01), FMI2_OK, "the instance goes on");
    println!("child done");
}

#[test]
fn freed_states_and_instances_are_refused_not_dereferenced() {
    if let Err(out) = in_child(module_path!(), "freed_states_and_instances_are_refused_not_dereferenced") {
        assert!(out.status.success(), "child died ({:?}):\n{}\n{}", out.status, text(&out.stdout), text(&out.stderr));
        assert!(text(&out.stdout).contains("child done"));
        return;
    }
    let api = Api::linked();
    let mut f = initialized(0, &[("v_0[2]", 0.5)]);
    assert_eq!(f.do_step(0.0, 0.1), FMI2_OK);
    let mut st: fmi2FMUstate = null_mut();
    assert_eq!(f.get_state(&mut st), FMI2_OK);
    let copy = st;
    assert_eq!(f.free_state(&mut st), FMI2_OK);
    assert!(st.is_null());
    assert_eq!(f.do_step(0.1, 0.1), FMI2_OK);
    // the stale copy: refused everywhere, and the instance is untouched
    assert_eq!(f.set_state(copy), FMI2_ERROR, "restore from a freed state");
    assert_eq!(f.last_successful_time(), (FMI2_OK, 0.2));
    let mut n = 0usize;
    assert_eq!(unsafe { (api.serialized_fmu_state_size)(f.c, copy, &mut n) }, FMI2_ERROR);
    let mut again = copy;
    assert_eq!(f.free_state(&mut again), FMI2_ERROR, "double free of a state");
    // a new state does not bring the old handle back to life
    let mut st2: fmi2FMUstate = null_mut();
    assert_eq!(f.get_state(&mut st2), FMI2_OK);
    assert_ne!(st2, copy);
    assert_eq!(f.set_state(copy), FMI2_ERROR);
    assert_eq!(f.free_state(&mut st2), FMI2_OK);
    // a freed instance: its handle does not drive a new instance
    let old = Fmu::new(api, "old", false).unwrap();
    let old_c = old.c;
    drop(old); // fmi2FreeInstance
    let mut new = initialized(0, &[]);
    assert_eq!(unsafe { (api.do_step)(old_c, 0.0, 0.5, 1) }, FMI2_ERROR);
    assert_eq!(unsafe { (api.terminate)(old_c) }, FMI2_ERROR);
    unsafe { (api.free_instance)(old_c) }; // ignored, no crash
    assert_eq!(new.last_successful_time(), (FMI2_OK, 0.0));
    assert_eq!(new.do_step(0.0, 0.1), FMI2_OK);
    // pointers that were never ours, even unmapped ones
    for junk in [0x10usize, 0xdead_0000, usize::MAX - 7] {
        assert_eq!(unsafe { (api.do_step)(junk as fmi2Component, 0.0, 0.1, 1) }, FMI2_ERROR);
        assert_eq!(new.set_state(junk as fmi2FMUstate), FMI2_ERROR);
        unsafe { (api.free_instance)(junk as fmi2Component) };
    }
    println!("child done");
}
