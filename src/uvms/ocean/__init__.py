"""The ocean around the vehicle: currents, waves, and their loads on the vehicle and arm.

- :mod:`uvms.ocean.current` — constant and Gauss–Markov currents with a depth profile;
- :mod:`uvms.ocean.spectra`, :mod:`uvms.ocean.waves` — Airy waves and irregular seas;
- :mod:`uvms.ocean.environment` — the ``"ocean"`` environment part: Morison loads of the
  current and the waves on the vehicle and on every strip point of the arm.

The models, their sources and units are in docs/environment.md.
"""

__all__: list[str] = []  # the modules are the API: uvms.ocean.current, .waves, .environment
