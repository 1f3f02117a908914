//! Serialized FMU state: versioned, size-checked, position-independent little-endian bytes.
//!
//! Layout: magic `C3PFMUST`, format version (u32), total length (u32), N_CASTERS (u32),
//! state length NS (u32), GUID (u32 length + bytes), then the fields of [`Core`] in a fixed
//! order (f64 as IEEE bits, so restoring is bit-exact), then a CRC-32 of all preceding bytes.

use crate::description::guid;
use crate::hash::crc32;
use crate::instance::{Core, Phase};
use crate::model::{Inputs, ModelParams, NS};
use c3p_generated::{Params, N_CASTERS as N};

const MAGIC: &[u8; 8] = b"C3PFMUST";
pub const FORMAT_VERSION: u32 = 1;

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

fn params_fields(p: &ModelParams) -> Vec<f64> {
    let ph = &p.phys;
    let mut v = vec![
        ph.h, ph.d, ph.r, ph.m_p, ph.i_p, ph.m_w, ph.i_wx, ph.i_wz, ph.m_l, ph.i_l, ph.e_l, p.k_p, p.k_i, p.lambda2,
        p.x_0, p.y_0, p.phi_0,
    ];
    v.extend_from_slice(&p.theta_s_0);
    v.extend_from_slice(&p.theta_x_0);
    v.extend_from_slice(&p.v_0);
    v.extend_from_slice(&[p.rel_tol, p.abs_tol, p.max_step]);
    v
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
    let [h, d, rr, m_p, i_p, m_w, i_wx, i_wz, m_l, i_l, e_l, k_p, k_i, lambda2, x_0, y_0, phi_0] = r.f64s::<17>()?;
    let theta_s_0 = r.f64s::<N>()?;
    let theta_x_0 = r.f64s::<N>()?;
    let v_0 = r.f64s::<3>()?;
    let [rel_tol, abs_tol, max_step] = r.f64s::<3>()?;
    let params = ModelParams {
        phys: Params { h, d, r: rr, m_p, i_p, m_w, i_wx, i_wz, m_l, i_l, e_l },
        mode,
        k_p,
        k_i,
        lambda2,
        x_0,
        y_0,
        phi_0,
        theta_s_0,
        theta_x_0,
        v_0,
        rel_tol,
        abs_tol,
        max_step,
        max_internal_steps,
    };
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
    Ok(Core {
        phase,
        params,
        inputs,
        t,
        y,
        h: hh,
        start_time,
        stop_time: has_stop.then_some(stop),
        last_successful_time,
    })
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
}
