"""L1 adaptive bottomhole-pressure controller of Li, Hovakimyan, Kaasa (eqs. 8-12, Remark 2)."""
