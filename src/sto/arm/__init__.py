"""The two-link arm of Meier & Bryson (1990) on the generic core.

``model`` (Eqs 1-5, errata 1 and 2), ``guess`` (the arm's names of a switch structure:
``ts``, ``te``, ``theta_e0``, ``us0``, ``ue0``; ``sto.Guess``), ``problems`` (given
distance, fixed end points, and the hooks they give the core), ``symmetry`` (mirror,
time reversal, canonical form), ``seed`` (the Seed program, Eqs 31-32), ``search``
(the arm's starts of the no-guess search), ``sweep`` (tf against D), ``regimes`` (the
structure classes of Fig. 4), ``collocation`` (an independent direct method, CasADi +
IPOPT) and ``draw``.
"""
