"""Reference equations for the C3P caster robot, written from /work/shared/spec/c3p-model.md.

Nothing here uses the Rust code or the FMU. Modules:

* ``params``       -- the parameter set (spec §3) and the FMU name mapping
* ``kinematics``   -- eqs (2), (3), (5), (7), g_cs, det, hip-line vectors (spec §2)
* ``closed_form``  -- M_r, h_r, forward dynamics, kinetic energy (spec §5)
* ``inverse``      -- DLS inverse dynamics (spec §6)
* ``dynamics_sympy`` -- independent derivation (Kane with 6 nonholonomic constraints, and
  Lagrange + projection) from the 3-D geometry, with a generated-source cache
* ``extensions_sympy`` -- the §10 real-robot extensions (CoM offset, dissipation, normal loads,
  axes-level loop, torque limit) for N casters: Kane and Lagrange derivations, ME f/y with the
  complex-step Jacobian, the FMU parameter map (``fmu_parameters``)
* ``slip_sympy``   -- the §11 slip model (unconstrained equations, regularised Coulomb contact,
  mode 1 with the sensed velocity of eq. 5) for N casters: sympy derivation from the 3-D bodies,
  derivatives, symbolic Jacobian, outputs; ``slip_simulate`` integrates it (Radau/BDF)
* ``scenarios``    -- the §7 scenario table as data
* ``simulate``     -- scipy solve_ivp simulation of the reference equations
"""
