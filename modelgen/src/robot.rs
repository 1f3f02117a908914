//! The caster platform built from a robot description: coordinates, bodies
//! (platform, steering links, wheels), and the no-slip constraints from which
//! J_inx and J_ins are derived.
//!
//! Frames and names (c3p-model.md §1): world frame N; `p = (X, Y, φ)`;
//! hip i at `H_i = (X, Y) + h·(cos(φ+α_i), sin(φ+α_i))`; leg heading
//! `β_i = φ + θs_i`; rolling direction `w_i = (−sin β_i, cos β_i)`, axle
//! `a_i = (cos β_i, sin β_i)`; wheel centre (and contact point) `C_i = H_i − d·w_i`,
//! link CoM `L_i = H_i − e_l·d·w_i`.

use crate::description::{Description, PHYSICAL};
use crate::expr::{Ctx, ExprId, SymId, SymKind};
use crate::mech::{Constraint, Coord, KineticTerm, System};
use std::collections::BTreeMap;

pub struct Robot {
    pub n_casters: usize,
    pub system: System,
    /// Parameter symbols by Rust field name.
    pub params: BTreeMap<&'static str, SymId>,
    /// Hip angles (rad).
    pub alpha: Vec<f64>,
    /// Coordinate indices: X, Y, φ, then θs_1..N, then θx_1..N.
    pub theta_s: Vec<usize>,
    pub theta_x: Vec<usize>,
}

impl Robot {
    pub fn build(ctx: &mut Ctx, desc: &Description) -> Robot {
        let n = desc.casters.len();
        let mut params = BTreeMap::new();
        for (field, _, _) in PHYSICAL {
            params.insert(field, ctx.symbol(field, SymKind::Param));
        }
        let mut coords = Vec::new();
        let mut coord = |ctx: &mut Ctx, name: &str| {
            let q = ctx.symbol(name, SymKind::Coordinate);
            let qdot = ctx.symbol(&format!("{name}_dot"), SymKind::Rate);
            coords.push(Coord { q, qdot });
        };
        for name in ["X", "Y", "phi"] {
            coord(ctx, name);
        }
        for i in 1..=n {
            coord(ctx, &format!("theta_s{i}"));
        }
        for i in 1..=n {
            coord(ctx, &format!("theta_x{i}"));
        }
        let theta_s: Vec<usize> = (3..3 + n).collect();
        let theta_x: Vec<usize> = (3 + n..3 + 2 * n).collect();
        let p = |ctx: &mut Ctx, k: &str| ctx.sym(params[k]);
        let (h, d, r) = (p(ctx, "h"), p(ctx, "d"), p(ctx, "r"));
        let (m_p, i_p, m_w, i_wx, i_wz) = (p(ctx, "m_p"), p(ctx, "i_p"), p(ctx, "m_w"), p(ctx, "i_wx"), p(ctx, "i_wz"));
        let (m_l, i_l, e_l) = (p(ctx, "m_l"), p(ctx, "i_l"), p(ctx, "e_l"));
        let x = ctx.sym(coords[0].q);
        let y = ctx.sym(coords[1].q);
        let phi = ctx.sym(coords[2].q);

        let mut terms = vec![
            KineticTerm::Translation { name: "platform".into(), mass: m_p, position: [x, y], frame_angle: Some(phi) },
            KineticTerm::Rotation { name: "platform yaw".into(), inertia: i_p, angle: phi },
        ];
        let mut constraints = Vec::new();
        let mut alpha = Vec::new();
        for (i, caster) in desc.casters.iter().enumerate() {
            let a_rad = caster.alpha_deg.to_radians();
            alpha.push(a_rad);
            let alpha_i = ctx.symbol(&format!("alpha{}", i + 1), SymKind::Constant(a_rad));
            let alpha_i = ctx.sym(alpha_i);
            let hip_angle = ctx.add(phi, alpha_i); // φ + α_i
            let theta_s_i = ctx.sym(coords[theta_s[i]].q);
            let beta = ctx.add(phi, theta_s_i); // β_i = φ + θs_i
            let theta_x_i = ctx.sym(coords[theta_x[i]].q);
            // p_NoH_N: hip position in N.
            let ch = ctx.cos(hip_angle);
            let sh = ctx.sin(hip_angle);
            let hx = ctx.mul(h, ch);
            let hy = ctx.mul(h, sh);
            let hip = [ctx.add(x, hx), ctx.add(y, hy)];
            let (cb, sb) = (ctx.cos(beta), ctx.sin(beta));
            let w = [ctx.neg(sb), cb];
            let a = [cb, sb];
            // Point at distance `k` behind the hip along −w: H − k·w.
            let behind = |ctx: &mut Ctx, k: ExprId| -> [ExprId; 2] {
                let kx = ctx.mul(k, w[0]);
                let ky = ctx.mul(k, w[1]);
                [ctx.sub(hip[0], kx), ctx.sub(hip[1], ky)]
            };
            let eld = ctx.mul(e_l, d);
            let link = behind(ctx, eld);
            let wheel = behind(ctx, d);
            let k = i + 1;
            terms.push(KineticTerm::Translation {
                name: format!("link {k}"),
                mass: m_l,
                position: link,
                frame_angle: Some(beta),
            });
            terms.push(KineticTerm::Rotation { name: format!("link {k} yaw"), inertia: i_l, angle: beta });
            terms.push(KineticTerm::Translation {
                name: format!("wheel {k}"),
                mass: m_w,
                position: wheel,
                frame_angle: Some(beta),
            });
            terms.push(KineticTerm::Rotation { name: format!("wheel {k} yaw"), inertia: i_wz, angle: beta });
            terms.push(KineticTerm::Rotation { name: format!("wheel {k} spin"), inertia: i_wx, angle: theta_x_i });
            // No slip at the contact point below the wheel centre.
            let sys_tmp = System { coords: coords.clone(), terms: vec![], constraints: vec![], independent: vec![] };
            let vcx = sys_tmp.rate_of(ctx, wheel[0]);
            let vcy = sys_tmp.rate_of(ctx, wheel[1]);
            let dot = |ctx: &mut Ctx, u: [ExprId; 2]| {
                let a0 = ctx.mul(vcx, u[0]);
                let a1 = ctx.mul(vcy, u[1]);
                ctx.add(a0, a1)
            };
            let along_w = dot(ctx, w);
            let txd = ctx.sym(coords[theta_x[i]].qdot);
            let roll = ctx.mul(r, txd);
            let rolling = ctx.sub(along_w, roll);
            let lateral = dot(ctx, a);
            constraints.push(Constraint { name: format!("rolling {k}"), expr: rolling });
            constraints.push(Constraint { name: format!("lateral {k}"), expr: lateral });
        }
        Robot {
            n_casters: n,
            system: System { coords, terms, constraints, independent: vec![0, 1, 2] },
            params,
            alpha,
            theta_s,
            theta_x,
        }
    }
}
