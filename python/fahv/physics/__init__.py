"""fahv.physics: first-principles 2-D model of the flexible air-breathing hypersonic vehicle.

Pure Python + numpy.  This package imports nothing from the rest of ``fahv`` so that it
can be loaded (and tested) standalone, before the compiled extension exists.
"""

from . import aero, engine, gasdynamics, geometry, model, structure
from .geometry import load_vehicle
from .model import TruthModel

__all__ = ["TruthModel", "aero", "engine", "gasdynamics", "geometry", "load_vehicle", "model", "structure"]
