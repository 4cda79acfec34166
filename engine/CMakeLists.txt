# breakup::engine: the physics of one run. Eigen, Embree and GeographicLib only; no files, no processes.
breakup_module(engine DEPS Eigen3::Eigen embree ${GeographicLib_LIBRARIES})
