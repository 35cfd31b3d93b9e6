"""genmos-spot: a genmos robot driver for Boston Dynamics Spot with an arm, through the Spot SDK.

:class:`genmos_spot.driver.SpotDriver` is the driver; :mod:`genmos_spot.standin` serves a Spot
stand-in from the SDK's own service definitions, for tests and dry runs without a robot.
"""

__all__ = ["__version__"]
__version__ = "0.1.0"
