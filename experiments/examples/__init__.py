"""Examples of a user's own process: plants the paper does not have, with their configs.

:mod:`.vandevusse` is a van de Vusse CSTR (a standard nonlinear benchmark whose
steady-state gain changes sign) written as a user would write a plant: a class with
the ``Plant`` protocol of :mod:`nlgpc.plants.base`, outside the core library. Its
config folder ``configs/`` (``plant/vandevusse.yaml``) is what a user's
``hydra.searchpath`` points at (docs/online.md). Both ship in the wheel as
``nlgpc_experiments.examples`` so the installed package can run them.
"""
