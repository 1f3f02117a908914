//! Serialized FMU state: versioned, size-checked, position-independent little-endian bytes.
//!
//! Layout: magic `C3PFMUST`, format version (u32), total length (u32), N_CASTERS (u32),
//! state length NS (u32), GUID (u32 length + bytes), then the fields of [`Core`] in a fixed
//! order (f64 as IEEE bits, so restoring is bit-exact), then a CRC-32 of all preceding bytes.

use crate::description::fmi2::guid;
use crate::fmi::func::Phase;
use crate::fmi::instance::Core;
use crate::fmi::shown::Shown;
use crate::model::{self, Params, EXTRA_PARAMS, NS};
use c3p_generated::N_CASTERS as N;
use c3p_model::{Inputs, ModelParams, Param};
use crc32fast::hash as crc32;

const MAGIC: &[u8; 8] = b"C3PFMUST";
pub const FORMAT_VERSION: u32 = 3;

struct W(Vec<u8>);

impl W {
    fn u8(&mut self, v: u8) {
        self.0.push(v);
    }
    fn u32(&mut self, v: u32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn i32(&mut self, v: i32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f64(&mut self, v: f64) {
        self.0.extend_from_slice(&v.to_bits().to_le_bytes());
    }
    fn f64s(&mut self, v: &[f64]) {
        for x in v {
            self.f64(*x);
        }
    }
}

struct R<'a> {
    b: &'a [u8],
    pos: usize,
}

impl<'a> R<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], String> {
        if self.pos + n > self.b.len() {
            return Err(format!("truncated at byte {}", self.pos));
        }
        let s = &self.b[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }
    fn u8(&mut self) -> Result<u8, String> {
        Ok(self.take(1)?[0])
    }
    fn u32(&mut self) -> Result<u32, String> {
        Ok(u32::from_le_bytes(self.take(4)?.try_into().unwrap()))
    }
    fn i32(&mut self) -> Result<i32, String> {
        Ok(i32::from_le_bytes(self.take(4)?.try_into().unwrap()))
    }
    fn f64(&mut self) -> Result<f64, String> {
        Ok(f64::from_bits(u64::from_le_bytes(self.take(8)?.try_into().unwrap())))
    }
    fn f64s<const K: usize>(&mut self) -> Result<[f64; K], String> {
        let mut a = [0.0; K];
        for x in a.iter_mut() {
            *x = self.f64()?;
        }
        Ok(a)
    }
}

fn params_fields(p: &Params) -> Vec<f64> {
    // every Real parameter, in the order of the one list (the physical ones first), then the
    // model's own (the slip model's contact)
    let extra = EXTRA_PARAMS.iter().map(|&f| model::extra_param(p, f).unwrap_or(f64::NAN));
    Param::all().map(|q| q.get(p)).chain(extra).collect()
}

pub fn serialize(c: &Core) -> Vec<u8> {
    let mut w = W(Vec::with_capacity(1024));
    w.0.extend_from_slice(MAGIC);
    w.u32(FORMAT_VERSION);
    w.u32(0); // total length, patched below
    w.u32(N as u32);
    w.u32(NS as u32);
    let g = guid();
    w.u32(g.len() as u32);
    w.0.extend_from_slice(g.as_bytes());
    w.u8(c.phase as u8);
    w.i32(c.params.mode);
    w.i32(c.params.max_internal_steps);
    w.f64s(&params_fields(&c.params));
    w.f64s(&c.inputs.tau);
    w.f64s(&c.inputs.v_ref);
    w.f64s(&c.inputs.a_ref);
    w.f64s(&c.inputs.t_set);
    w.f64(c.t);
    w.f64s(&c.y);
    w.f64(c.h);
    w.f64(c.start_time);
    w.u8(c.stop_time.is_some() as u8);
    w.f64(c.stop_time.unwrap_or(0.0));
    w.f64(c.last_successful_time);
    let total = (w.0.len() + 4) as u32;
    w.0[12..16].copy_from_slice(&total.to_le_bytes());
    let crc = crc32(&w.0);
    w.u32(crc);
    w.0
}

/// Length of a serialized state (it does not depend on the values).
pub fn serialized_size() -> usize {
    serialize(&Core::new()).len()
}

pub fn deserialize(b: &[u8]) -> Result<Core, String> {
    if b.len() < 24 || &b[..8] != MAGIC {
        return Err("not a serialized C3P FMU state (bad magic)".into());
    }
    let mut r = R { b, pos: 8 };
    let version = r.u32()?;
    if version != FORMAT_VERSION {
        return Err(format!("format version {version}, expected {FORMAT_VERSION}"));
    }
    let total = r.u32()? as usize;
    if total != b.len() {
        return Err(format!("size {} does not match the recorded size {total}", b.len()));
    }
    let crc = u32::from_le_bytes(b[b.len() - 4..].try_into().unwrap());
    if crc != crc32(&b[..b.len() - 4]) {
        return Err("checksum mismatch (corrupted state)".into());
    }
    let n = r.u32()? as usize;
    let ns = r.u32()? as usize;
    if n != N || ns != NS {
        return Err(format!("state of a model with {n} casters / {ns} states, this FMU has {N} / {NS}"));
    }
    let glen = r.u32()? as usize;
    let g = r.take(glen)?;
    if g != guid().as_bytes() {
        return Err(format!("state of another FMU (guid {}), this is {}", String::from_utf8_lossy(g), guid()));
    }
    let phase = Phase::from_u8(r.u8()?).ok_or("bad phase")?;
    let mode = r.i32()?;
    let max_internal_steps = r.i32()?;
    // set as fmi2SetReal sets them (nothing prepared yet): a state saved before initialization
    // may hold parameters out of their range, whose prepared values would divide by zero
    let mut params = model::params_of(ModelParams::default());
    (params.mode, params.max_internal_steps) = (mode, max_internal_steps);
    for p in Param::all() {
        p.set(&mut params, r.f64()?);
    }
    for &f in EXTRA_PARAMS {
        model::set_extra_param(&mut params, f, r.f64()?);
    }
    let inputs = Inputs { tau: r.f64s::<N>()?, v_ref: r.f64s::<3>()?, a_ref: r.f64s::<3>()?, t_set: r.f64s::<3>()? };
    let t = r.f64()?;
    let y = r.f64s::<NS>()?;
    let hh = r.f64()?;
    let start_time = r.f64()?;
    let has_stop = r.u8()? != 0;
    let stop = r.f64()?;
    let last_successful_time = r.f64()?;
    if r.pos + 4 != b.len() {
        return Err("trailing bytes".into());
    }
    let core = Core {
        phase,
        params,
        inputs,
        t,
        y,
        h: hh,
        start_time,
        stop_time: has_stop.then_some(stop),
        last_successful_time,
    };
    check_contents(&core).map_err(|e| format!("invalid contents: {e}"))?;
    let mut core = core;
    // derived from the parameters, not part of the bytes (and only of valid ones)
    if core.params.validate().is_ok() {
        core.params.refresh();
    }
    Ok(core)
}

fn finite(what: &str, v: &[f64]) -> Result<(), String> {
    match v.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(k) if v.len() == 1 => Err(format!("{what} = {:?} is not finite", Shown(v[k]))),
        Some(k) => Err(format!("{what}[{}] = {:?} is not finite", k + 1, Shown(v[k]))),
    }
}

/// The decoded values must be ones an instance can reach through the FMI calls: a structurally
/// sound state with a valid checksum can still have been edited (and re-checksummed).
/// * time, step-size proposal, start/stop/last successful time, continuous state (including the
///   PI integrator), inputs and t_set are finite; stopTime ≥ startTime as fmi2SetupExperiment
///   requires;
/// * every parameter is finite, `mode` is 0 or 1, `max_internal_steps` ≥ 1 (fmi2SetReal and
///   fmi2SetInteger refuse anything else);
/// * once initialized (StepComplete, Terminated) the parameters also pass the checks of
///   fmi2ExitInitializationMode ([`ModelParams::validate`]). Before that, physically invalid
///   values can legitimately be in a saved state: they are refused at initialization.
pub fn check_contents(c: &Core) -> Result<(), String> {
    finite("time", &[c.t])?;
    finite("continuous state", &c.y)?;
    finite("solver step-size proposal", &[c.h])?;
    finite("startTime", &[c.start_time])?;
    if let Some(stop) = c.stop_time {
        if !(stop.is_finite() && stop >= c.start_time) {
            let stop = Shown(stop);
            return Err(format!("stopTime = {stop:?} must be finite and >= startTime = {:?}", c.start_time));
        }
    }
    finite("last successful time", &[c.last_successful_time])?;
    finite("input tau", &c.inputs.tau)?;
    finite("input v_ref", &c.inputs.v_ref)?;
    finite("input a_ref", &c.inputs.a_ref)?;
    finite("t_set", &c.inputs.t_set)?;
    let p = &c.params;
    if p.mode != 0 && p.mode != 1 {
        return Err(format!("parameter mode = {} must be 0 or 1", p.mode));
    }
    if let Some(why) = c3p_model::max_internal_steps_refusal(p.max_internal_steps) {
        return Err(format!("parameter {why}"));
    }
    // Every Real parameter, from the one list: the single values first, then the elements of the
    // per-caster and per-axis groups (so the first non-finite one named is the same as before).
    let (single, elements): (Vec<Param>, Vec<Param>) = Param::all().partition(|q| !q.name().ends_with(']'));
    for q in single.into_iter().chain(elements) {
        finite(&format!("parameter {}", q.name()), &[q.get(p)])?;
    }
    for &f in EXTRA_PARAMS {
        let v = model::extra_param(p, f).unwrap_or(f64::NAN);
        finite(&format!("parameter {}", crate::variables::param_name(f)), &[v])?;
    }
    if c.phase.initialized() {
        p.validate().map_err(|e| format!("{e} (state of an initialized instance)"))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_is_bit_exact_and_checked() {
        let mut c = Core::new();
        c.t = 1.2345678901234567;
        c.y[4] = -0.1;
        c.y[NS - 1] = 1e-300;
        c.params.mode = 1;
        c.params.phys.d = 0.05;
        c.inputs.t_set = [0.1, 0.2, 0.3];
        c.stop_time = Some(10.0);
        c.phase = Phase::StepComplete;
        let b = serialize(&c);
        assert_eq!(b.len(), serialized_size());
        assert_eq!(deserialize(&b).unwrap(), c);
        // truncated, extended, corrupted, wrong magic
        assert!(deserialize(&b[..b.len() - 1]).is_err());
        let mut longer = b.clone();
        longer.push(0);
        assert!(deserialize(&longer).is_err());
        let mut bad = b.clone();
        bad[100] ^= 1;
        assert!(deserialize(&bad).unwrap_err().contains("checksum"));
        assert!(deserialize(b"nonsense").is_err());
        assert!(deserialize(&[]).is_err());
    }

    /// An initialized state with distinctive values, so that each field can be found in the bytes.
    fn distinctive_core() -> Core {
        let mut c = Core::new();
        c.phase = Phase::StepComplete;
        c.t = 1.2345678901234567;
        c.y[4] = -0.123456789;
        c.y[NS - 1] = 0.0987654321;
        c.h = 0.0123456789;
        c.params.phys.d = 0.0412345;
        c.params.phys.e_l = 0.4321;
        c.params.k_p = 4.321;
        c.inputs.tau[1] = 0.75319;
        c.inputs.v_ref[2] = 0.31415;
        c.start_time = 0.625;
        c.stop_time = Some(10.5);
        c.last_successful_time = 1.2345;
        c
    }

    /// Replaces the f64 `old` (must occur once) by `new` and recomputes the checksum.
    fn tamper_f64(b: &[u8], old: f64, new: f64) -> Vec<u8> {
        let pat = old.to_bits().to_le_bytes();
        let hits: Vec<usize> = (0..b.len() - 8).filter(|&k| b[k..k + 8] == pat).collect();
        assert_eq!(hits.len(), 1, "{old} found {} times", hits.len());
        let mut x = b.to_vec();
        x[hits[0]..hits[0] + 8].copy_from_slice(&new.to_bits().to_le_bytes());
        rechecksum(&mut x);
        x
    }

    fn rechecksum(x: &mut [u8]) {
        let n = x.len();
        let crc = crc32(&x[..n - 4]);
        x[n - 4..].copy_from_slice(&crc.to_le_bytes());
    }

    #[test]
    fn tampered_contents_with_valid_checksum_are_refused() {
        let c = distinctive_core();
        let b = serialize(&c);
        assert_eq!(deserialize(&b).unwrap(), c);
        // a harmless edit with a recomputed checksum is still accepted
        assert_eq!(deserialize(&tamper_f64(&b, 0.31415, 0.2)).unwrap().inputs.v_ref[2], 0.2);
        let cases: [(f64, f64, &str); 14] = [
            (c.t, f64::NAN, "time = NaN"),
            (c.t, f64::INFINITY, "time = inf"),
            (-0.123456789, f64::NAN, "continuous state[5] = NaN"),
            (0.0987654321, f64::NEG_INFINITY, "continuous state["),
            (0.0123456789, f64::NAN, "step-size proposal = NaN"),
            (0.0412345, -0.04, "parameter d = -4e-2 is outside its range"),
            (0.0412345, f64::NAN, "parameter d"),
            (0.4321, 1.5, "parameter e_l = 1.5e0 is outside its range"),
            (4.321, -1.0, "parameter K_p"),
            (0.75319, f64::NAN, "input tau[2] = NaN"),
            (0.31415, f64::INFINITY, "input v_ref[3] = inf"),
            (10.5, 0.25, "stopTime = 0.25 must be finite and >= startTime = 0.625"),
            (0.625, f64::NAN, "startTime = NaN"),
            (1.2345, f64::INFINITY, "last successful time = inf"),
        ];
        for (old, new, what) in cases {
            let e = deserialize(&tamper_f64(&b, old, new)).unwrap_err();
            assert!(e.starts_with("invalid contents: ") && e.contains(what), "{old} -> {new}: {e}");
        }
        // mode (i32 right after the phase byte, which follows the GUID)
        let at = 28 + guid().len();
        assert_eq!(b[at], Phase::StepComplete as u8);
        for (mode, what) in [(2i32, "mode = 2"), (-1, "mode = -1")] {
            let mut x = b.clone();
            x[at + 1..at + 5].copy_from_slice(&mode.to_le_bytes());
            rechecksum(&mut x);
            assert!(deserialize(&x).unwrap_err().contains(what));
        }
        let mut x = b.clone();
        x[at + 5..at + 9].copy_from_slice(&0i32.to_le_bytes());
        rechecksum(&mut x);
        assert!(deserialize(&x).unwrap_err().contains("max_internal_steps = 0"));
    }

    #[test]
    fn physically_invalid_parameters_are_fine_before_initialization() {
        // fmi2SetReal takes e_l = 1.5 in the Instantiated state (it is refused at
        // fmi2ExitInitializationMode): such a saved state round-trips
        let mut c = distinctive_core();
        c.phase = Phase::Instantiated;
        c.params.phys.e_l = 1.5;
        assert_eq!(deserialize(&serialize(&c)).unwrap(), c);
        c.phase = Phase::Terminated;
        assert!(deserialize(&serialize(&c)).unwrap_err().contains("e_l"));
        // but non-finite values never are
        let mut c = distinctive_core();
        c.phase = Phase::InitializationMode;
        c.params.v_0[1] = f64::NAN;
        assert!(deserialize(&serialize(&c)).unwrap_err().contains("parameter v_0[2] = NaN"));
    }
}
