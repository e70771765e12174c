"""dpdbridge: many-body DPD of capillary liquid bridges."""

__version__ = "0.1.0"
