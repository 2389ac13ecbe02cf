"""Boost to orbit: Martinsen (1968), boost-model.md.

Modules: ``orbital`` (Appendices I/II, required velocity), ``vehicle`` (stage, Table 4 and
aerodynamic data), ``propulsion``, ``aero``, ``autopilot`` (AGC), ``guidance`` (phases),
``dynamics`` (the 19-state derivative) and ``flight`` (a fixed-step RK4 driver).
"""
