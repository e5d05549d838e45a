"""Measurement shared by the YADE child and the analysis: the surface profile, the angles of repose,
the mass flow and the MSE of eq. 1 / eq. 2, plain numpy on saved particle data."""
