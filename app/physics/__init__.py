"""Physics of self-aligning inertial platforms (M. E. Bott, 1971, chapters IV–VI).

Pure Python/numpy/scipy, SI units and radians inside. Modules:

* :mod:`app.physics.units` — angle/rate/acceleration units and angle formatting;
* :mod:`app.physics.defaults` — the thesis's default inputs and the ±85° latitude limit;
* :mod:`app.physics.earth` — Earth model presets (``wgs84``, ``bott1971``);
* :mod:`app.physics.loops` — a package: loop gain design (``gains``, 5.65–5.70), error sources
  and Earth-rate errors (``sources``, 5.1–5.10), state-space loop models, roots and transfer
  functions (``models``); defines the sign conventions;
* :mod:`app.physics.budget` — closed-form steady-state error budget (5.18–5.64, 5.89–5.91);
* :mod:`app.physics.response` — exact linear and nonlinear alignment time responses (and
  ``power_orbit``, the propagation the simulated bench uses too);
* :mod:`app.physics.readout` — readout error combination (6.3–6.4, VI.E);
* :mod:`app.physics.readiness` — the designed loops' transients in closed form and the
  alignment time after which they have settled (a platform's "ready" indication, IV, V.D);
* :mod:`app.physics.thesis` — printed-versus-computed values of V.D and VI.
"""
