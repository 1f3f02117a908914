//! Runs a test's body in a child process with the floating-point traps on.

use std::os::unix::process::ExitStatusExt;
use std::process::Command;

// glibc's <fenv.h> (x86_64): the traps an importer may enable
const FE_INVALID: i32 = 0x01;
const FE_DIVBYZERO: i32 = 0x04;

extern "C" {
    fn feenableexcept(excepts: i32) -> i32;
}

const CHILD: &str = "C3P_FP_TRAPS_CHILD";

/// In the child (`C3P_FP_TRAPS_CHILD` = `name`): enables the traps and runs `body`. In the
/// parent: runs the child and fails unless it exits cleanly.
pub fn in_trapping_child(name: &str, body: fn()) {
    if std::env::var(CHILD).as_deref() == Ok(name) {
        // SAFETY: feenableexcept only sets this thread's floating-point control word
        let before = unsafe { feenableexcept(FE_INVALID | FE_DIVBYZERO) };
        assert!(before >= 0, "feenableexcept failed");
        body();
        return;
    }
    let out = Command::new(std::env::current_exe().expect("test binary"))
        .args([name, "--exact", "--nocapture", "--test-threads=1"])
        .env(CHILD, name)
        .output()
        .expect("run the child test");
    let text = |b: &[u8]| String::from_utf8_lossy(b).into_owned();
    // what the child printed (a fuzz summary, say), for `--nocapture`
    print!("{}", text(&out.stdout));
    assert!(
        out.status.success(),
        "{name} under FE_INVALID | FE_DIVBYZERO traps: {} (signal {:?}; SIGFPE is 8)\n{}\n{}",
        out.status,
        out.status.signal(),
        text(&out.stdout),
        text(&out.stderr)
    );
}
