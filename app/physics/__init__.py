"""Physics of self-aligning inertial platforms (M. E. Bott, 1971, chapters IV–VI).

Pure Python/numpy/scipy, SI units and radians inside. Modules:

* :mod:`app.physics.units` — angle/rate/acceleration units and angle formatting;
* :mod:`app.physics.earth` — Earth model presets (``wgs84``, ``bott1971``);
* :mod:`app.physics.loops` — loop gain design (5.65–5.70), error sources, Earth-rate errors
  (5.1–5.10), state-space loop models and transfer functions; defines the sign conventions;
* :mod:`app.physics.budget` — closed-form steady-state error budget (5.18–5.64, 5.89–5.91);
* :mod:`app.physics.response` — exact linear and nonlinear alignment time responses;
* :mod:`app.physics.readout` — readout error combination (6.3–6.4, VI.E);
* :mod:`app.physics.thesis` — printed-versus-computed values of V.D and VI.
"""
