# Renderers of the synthetic fisheye streams (Embree ray tracer, OSMesa rasterizer).
# They draw any render::Scene; the parking garage itself is built in sim/.
# May use mfvins camera models and geometry; never the estimator.
find_package(TBB REQUIRED)
add_library(mfvins_renderer scene.cc true_lens.cc renderer.cc embree_renderer.cc
                            osmesa_renderer.cc render_rig.cc)
target_link_libraries(mfvins_renderer
  PUBLIC mfvins_io opencv_core
  PRIVATE opencv_imgproc embree TBB::tbb PkgConfig::OSMESA)
