"""genmos-movo: a genmos robot driver for the Kinova MOVO (ROS) through rosbridge (roslibpy).

:class:`genmos_movo.driver.MovoDriver` is the driver; :mod:`genmos_movo.standin` is a loopback
rosbridge-protocol server with a MOVO behind it, for tests and dry runs.
"""

__version__ = "0.1.0"
