"""fahv.physics: first-principles 2-D model of the flexible air-breathing hypersonic vehicle.

Pure Python + numpy.  This package imports nothing from the rest of ``fahv`` so that it
can be loaded (and tested) standalone, before the compiled extension exists.
"""

from . import gasdynamics, structure

__all__ = ["gasdynamics", "structure"]
