"""The regression baseline and tolerances of this version, shipped as package data (``wmrsim bench``)."""
