"""Post-processing of dpdbridge runs and the analytic capillary-bridge model."""
