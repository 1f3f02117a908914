//! What a fuzz run did and found.

use c3p_loader::fmi2::FUNCTION_NAMES;
use std::collections::BTreeMap;

/// One finding: a kind (deduplicated) with its first occurrence.
#[derive(Clone, Debug)]
pub struct Finding {
    pub kind: String,
    pub first_call: u64,
    pub detail: String,
    pub count: u64,
}

/// What a run did and found.
#[derive(Clone, Debug, Default)]
pub struct Report {
    pub seed: u64,
    pub origin: String,
    pub calls: u64,
    /// Calls per function (including the checking calls the driver makes after a step).
    pub per_function: BTreeMap<&'static str, u64>,
    /// (function, status) → count.
    pub statuses: BTreeMap<(&'static str, &'static str), u64>,
    pub findings: BTreeMap<String, Finding>,
    pub steps_ok: u64,
    pub steps_discard: u64,
    pub simulated_time: f64,
    pub instances: u64,
    pub states_created: u64,
    pub states_freed: u64,
    pub log_messages: u64,
    pub steps_past_stop_time_accepted: u64,
    pub crafted_states_accepted: u64,
    /// Largest relative output-consistency residual seen after an OK step.
    pub max_residual: f64,
}

impl Report {
    /// Records a finding of `kind` (deduplicated; the first occurrence's detail is kept).
    pub fn finding(&mut self, kind: &str, detail: String) {
        let call = self.calls;
        let e = self.findings.entry(kind.to_string()).or_insert(Finding {
            kind: kind.to_string(),
            first_call: call,
            detail,
            count: 0,
        });
        e.count += 1;
    }

    pub fn status_count(&self, status: &str) -> u64 {
        self.statuses.iter().filter(|((_, s), _)| *s == status).map(|(_, n)| n).sum()
    }

    pub fn summary(&self) -> String {
        use std::fmt::Write;
        let mut o = String::new();
        let _ = writeln!(o, "fuzz summary: seed {}, functions from {}", self.seed, self.origin);
        let _ = writeln!(
            o,
            "  {} calls; statuses: OK {}, Warning {}, Discard {}, Error {}, Fatal {}, Pending {}",
            self.calls,
            self.status_count("OK"),
            self.status_count("Warning"),
            self.status_count("Discard"),
            self.status_count("Error"),
            self.status_count("Fatal"),
            self.status_count("Pending")
        );
        let _ = writeln!(
            o,
            "  {} instances, {} FMU states created / {} freed, {} log messages",
            self.instances, self.states_created, self.states_freed, self.log_messages
        );
        let _ = writeln!(
            o,
            "  doStep: {} OK, {} Discard, {:.3} s simulated; max output residual {:.2e}",
            self.steps_ok, self.steps_discard, self.simulated_time, self.max_residual
        );
        let _ = writeln!(
            o,
            "  observations: {} steps past stopTime accepted, {} crafted (re-checksummed) states accepted",
            self.steps_past_stop_time_accepted, self.crafted_states_accepted
        );
        let _ = writeln!(o, "  calls per function (status counts):");
        for f in FUNCTION_NAMES {
            let n = self.per_function.get(f).copied().unwrap_or(0);
            let st: Vec<String> =
                self.statuses.iter().filter(|((g, _), _)| g == f).map(|((_, s), k)| format!("{s} {k}")).collect();
            let _ = writeln!(o, "    {f:<30} {n:>9}  {}", st.join(", "));
        }
        if self.findings.is_empty() {
            let _ = writeln!(o, "  findings: none");
        } else {
            let _ = writeln!(o, "  findings ({} kinds):", self.findings.len());
            for f in self.findings.values() {
                let _ = writeln!(o, "    [{}x, first at call {}] {}: {}", f.count, f.first_call, f.kind, f.detail);
            }
        }
        o
    }
}
