//! FMU states: serialization with wrong sizes and buffers, and deserialization of truncated,
//! extended, bit-flipped, crafted (re-checksummed) and valid byte strings.

use super::shadow::{default_core, err_if, Core, Expect, MAX_BYTES};
use super::Fuzzer;
use c3p_fmu::fmi2::types::*;
use crc32fast::hash as crc32;
use std::ptr::{null, null_mut};

impl Fuzzer {
    pub(super) fn fuzz_serialize(&mut self, c: fmi2Component) -> (fmi2Status, Expect, String) {
        if self.states.is_empty() || self.rng.chance(0.05) {
            let mut buf = vec![0u8; 4096];
            let s =
                unsafe { (self.api.serialize_fmu_state)(c, null_mut(), buf.as_mut_ptr() as *mut fmi2Byte, buf.len()) };
            return (s, Expect::Is(FMI2_ERROR), "NULL state".into());
        }
        let k = self.rng.below(self.states.len());
        let st = self.states[k].ptr;
        let mut n = 0usize;
        let s0 = unsafe { (self.api.serialized_fmu_state_size)(c, st, &mut n) };
        self.count("fmi2SerializedFMUstateSize", Some(s0));
        if s0 != FMI2_OK {
            self.finding("fmi2SerializedFMUstateSize of a live state failed", format!("{s0}"));
            return (FMI2_ERROR, Expect::Is(FMI2_ERROR), String::new());
        }
        let variant = self.rng.below(10);
        let (size, null_buf) = match variant {
            0 => (n - 1, false),
            1 => (self.rng.below(n), false),
            2 => (n, true),
            3 => (n + 100, false),
            _ => (n, false),
        };
        let mut buf = vec![0xAAu8; n + 100];
        let s = unsafe {
            (self.api.serialize_fmu_state)(
                c,
                st,
                if null_buf { null_mut() } else { buf.as_mut_ptr() as *mut fmi2Byte },
                size,
            )
        };
        let bad = size < n || null_buf;
        if s == FMI2_OK && !bad {
            if buf[n..].iter().any(|&b| b != 0xAA) {
                self.finding("fmi2SerializeFMUstate wrote past the serialized size", String::new());
            }
            buf.truncate(n);
            if self.bytes.len() >= MAX_BYTES {
                self.bytes.remove(0);
            }
            self.bytes.push((buf, self.states[k].core.clone()));
        }
        (s, err_if(bad), format!("size {size} of {n}, NULL buffer {null_buf}"))
    }

    pub(super) fn fuzz_deserialize(&mut self, c: fmi2Component) -> (fmi2Status, Expect, String) {
        let null_arg = self.rng.chance(0.03);
        let (bytes, core, kind): (Vec<u8>, Option<Core>, &str) = if self.bytes.is_empty() || self.rng.chance(0.1) {
            let n = *self.rng.pick(&[0usize, 8, 24, 100, 700]);
            let mut b: Vec<u8> = (0..n).map(|_| self.rng.next_u64() as u8).collect();
            if n >= 8 && self.rng.chance(0.5) {
                b[..8].copy_from_slice(b"C3PFMUST");
            }
            (b, None, "garbage")
        } else {
            let (b, core) = self.bytes[self.rng.below(self.bytes.len())].clone();
            let len = b.len();
            match self.rng.below(8) {
                0 => (b[..self.rng.below(len)].to_vec(), None, "truncated"),
                1 => {
                    let mut x = b.clone();
                    x.push(0);
                    (x, None, "extended")
                }
                2 => {
                    let mut x = b.clone();
                    let p = self.rng.below(len);
                    x[p] ^= 1 << self.rng.below(8);
                    (x, None, "bit flip")
                }
                3 => {
                    // crafted: a changed byte in the payload with a valid checksum
                    let mut x = b.clone();
                    let p = 60 + self.rng.below(len - 64);
                    x[p] ^= (1 + self.rng.below(255)) as u8;
                    let crc = crc32(&x[..len - 4]);
                    x[len - 4..].copy_from_slice(&crc.to_le_bytes());
                    (x, None, "crafted")
                }
                _ => (b, Some(core), "valid"),
            }
        };
        let reuse = !self.states.is_empty() && self.rng.chance(0.3);
        let mut fresh: fmi2FMUstate = null_mut();
        let k = if reuse { self.rng.below(self.states.len()) } else { 0 };
        let slot: *mut fmi2FMUstate = if null_arg {
            null_mut()
        } else if reuse {
            &mut self.states[k].ptr
        } else {
            &mut fresh
        };
        let null_bytes = !bytes.is_empty() && self.rng.chance(0.03);
        let s = unsafe {
            (self.api.de_serialize_fmu_state)(
                c,
                if null_bytes { null() } else { bytes.as_ptr() as *const fmi2Byte },
                bytes.len(),
                slot,
            )
        };
        if s == FMI2_OK {
            let tainted_core = Core { tainted: true, ..default_core() };
            let new_core = match (&core, kind) {
                (Some(cc), _) => cc.clone(),
                _ => tainted_core,
            };
            if kind == "crafted" {
                self.report.crafted_states_accepted += 1;
            }
            if reuse && !null_arg {
                self.states[k].core = new_core;
            } else if !fresh.is_null() {
                self.report.states_created += 1;
                self.push_state(fresh, new_core);
            }
        }
        let want = if null_arg || null_bytes {
            Expect::Is(FMI2_ERROR)
        } else {
            match kind {
                "valid" => Expect::Is(FMI2_OK),
                "crafted" => Expect::Either(FMI2_OK, FMI2_ERROR),
                _ => Expect::Is(FMI2_ERROR),
            }
        };
        (s, want, format!("{kind}, {} bytes, reuse {reuse}, NULL arg {null_arg}, NULL bytes {null_bytes}", bytes.len()))
    }
}
