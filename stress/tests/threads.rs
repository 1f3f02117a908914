//! Issue 7 part 3: 8 threads, each driving its own instance, give results bitwise identical
//! to serial runs (every output after every step, and the final serialized FMU state).

use c3p_loader::fmi2::Api;
use c3p_stress::scenarios::run_recorded;
use std::sync::Barrier;

const THREADS: usize = 8;
const STEPS: usize = 1500;

#[test]
fn eight_threads_match_serial_runs_bitwise() {
    let api = Api::linked();
    let serial: Vec<Vec<u64>> = (0..THREADS).map(|k| run_recorded(api, k, STEPS).unwrap()).collect();
    // the scenarios differ from each other (so equality below is not trivial)
    for k in 1..THREADS {
        assert_ne!(serial[k], serial[0]);
    }
    // twice, with the threads started together
    for round in 0..2 {
        let barrier = Barrier::new(THREADS);
        let parallel: Vec<Vec<u64>> = std::thread::scope(|s| {
            let hs: Vec<_> = (0..THREADS)
                .map(|k| {
                    let b = &barrier;
                    s.spawn(move || {
                        b.wait();
                        // round 1 shifts the scenarios across threads
                        run_recorded(api, (k + round) % THREADS, STEPS).unwrap()
                    })
                })
                .collect();
            hs.into_iter().map(|h| h.join().unwrap()).collect()
        });
        for (k, par) in parallel.iter().enumerate() {
            let sc = (k + round) % THREADS;
            assert_eq!(par.len(), serial[sc].len());
            if let Some(i) = par.iter().zip(&serial[sc]).position(|(a, b)| a != b) {
                panic!("round {round}, thread {k} (scenario {sc}): first difference at value {i}");
            }
        }
    }
}

#[test]
fn threads_through_the_cdylib_match_the_linked_functions() {
    let Some(lib) = c3p_loader::built_cdylib() else {
        eprintln!("no libc3p_fmu.so next to the test binary: skipped");
        return;
    };
    let so = Api::load(&lib).unwrap();
    let linked = Api::linked();
    let results: Vec<(Vec<u64>, Vec<u64>)> = std::thread::scope(|s| {
        let hs: Vec<_> = (0..4)
            .map(|k| s.spawn(move || (run_recorded(so, k, 300).unwrap(), run_recorded(linked, k, 300).unwrap())))
            .collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for (k, (a, b)) in results.iter().enumerate() {
        assert!(a == b, "scenario {k}: the cdylib and the linked rlib differ");
    }
}
