# Renderers of the synthetic fisheye streams (Embree ray tracer, OSMesa rasterizer).
# May use mfvins camera models and geometry; never the estimator.
