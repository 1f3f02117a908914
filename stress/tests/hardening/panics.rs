//! Item 8, a caught panic stays in the FMU's log, not on the host's stderr.

use super::common::{in_child, initialized, text};
use c3p_fmu::fmi2::types::*;

#[test]
fn a_caught_panic_goes_to_the_fmu_log_not_to_stderr() {
    if let Err(out) = in_child(module_path!(), "a_caught_panic_goes_to_the_fmu_log_not_to_stderr") {
        let (o, e) = (text(&out.stdout), text(&out.stderr));
        assert!(out.status.success(), "child failed:\n{o}\n{e}");
        assert!(o.contains("FMU log: fmi2GetVersion: internal error (panic: boom-in-the-fmu at "), "{o}");
        assert!(!e.contains("boom-in-the-fmu"), "the caught panic reached the host's stderr:\n{e}");
        // other code's panics still go through the host's hook
        assert!(e.contains("a host panic"), "the host's own panic was not printed:\n{e}");
        return;
    }
    let mut f = initialized(0, &[]);
    let st = c3p_fmu::fmi2::guard(f.c, c3p_fmu::fmi::func::Func::GetVersion, |_| panic!("boom-in-the-fmu"));
    assert_eq!(st, FMI2_FATAL);
    for m in f.log.take() {
        println!("FMU log: {}", m.text);
    }
    assert_eq!(f.do_step(0.0, 0.1), FMI2_FATAL);
    let r = std::panic::catch_unwind(|| panic!("a host panic"));
    assert!(r.is_err());
    println!("child done");
}
