"""Bottomhole pressure and flow estimator of Li, Hovakimyan, Kaasa (eqs. 2-5)."""
