"""Boost to orbit: Martinsen (1968), docs/model/boost.md; validation in docs/validation/boost.md.

Modules: ``orbital`` (Appendices I/II, required velocity), ``vehicle`` (stage, Table 4 and
aerodynamic data), ``propulsion``, ``aero``, ``autopilot`` (AGC), ``guidance`` (phases and
manual attitude hold), ``dynamics`` (the 19-state derivative), ``flight`` (the per-step
driver and fast-time ``fly``), ``scenario`` (boost TOML files and the feasibility refusal),
``simulation`` (the frame-stepping core for the server), ``table2`` / ``table3`` (comparisons).
"""
