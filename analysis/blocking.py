"""Mean and standard error of a correlated time series by block averaging: the engine's
estimator (`dpdbridge.blocking`), which also decides when an adaptive u-step has sampled
enough (shear.target_error), so that the run and its analysis read the same error bar."""

from dpdbridge.blocking import BlockEstimate, block_average

__all__ = ["BlockEstimate", "block_average"]
