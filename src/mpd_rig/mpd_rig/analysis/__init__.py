"""What a run (offline or recorded) is measured with: KPIs, the linearised loop, stability
margins, the choke benchmark's tests, the paper's claims, figures."""
