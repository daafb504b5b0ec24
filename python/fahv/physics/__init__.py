"""fahv.physics: first-principles 2-D model of the flexible air-breathing hypersonic vehicle.

Pure Python + numpy.  This package imports nothing from the rest of ``fahv`` so that it
can be loaded (and tested) standalone, before the compiled extension exists.
"""

from . import gasdynamics, structure, geometry, aero, engine, model
from .model import TruthModel
from .geometry import load_vehicle

__all__ = ["gasdynamics", "structure", "geometry", "aero", "engine", "model", "TruthModel", "load_vehicle"]
