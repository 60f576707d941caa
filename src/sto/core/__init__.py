"""The generic STO core: any bang-bang system, any boundary conditions.

``system`` (the control-affine dynamics and their Jacobians), ``problem`` (Eqs 7-9),
``simulate`` (arcs and sensitivities, Eqs 6, 23-27), ``pontryagin`` (Eqs 10-21, the
certificate), ``methods`` (STO's methods on one switch structure, Eqs 22-30),
``optimize`` (the switch structure managed around them), ``solution`` (the generic guess and
the solution), ``search`` (many starts) and ``solve``. It imports nothing of the package
but itself and :mod:`sto.errors`.
"""
