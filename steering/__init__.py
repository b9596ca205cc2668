"""Electronically actuated Pitman arm steering (Aparow et al. 2016): plant, tracking loop, validation.

Public entry points:

- :func:`steering.parameters.load_plant_preset` / :func:`steering.parameters.load_rig_preset`
- :mod:`steering.plant` — states, inputs and the pure ``derivatives(t, x, u, p)``
- :mod:`steering.integrator` — the fixed-step sub-stepped integrator used by every loop
- :mod:`steering.control` — cascaded PID and Karnopp friction compensation
- :mod:`steering.simulate` — closed-loop tracking runs (model or emulated rig)
"""
