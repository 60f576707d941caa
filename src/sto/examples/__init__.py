"""Bang-bang systems other than the arm, built on :mod:`sto.core` alone."""
