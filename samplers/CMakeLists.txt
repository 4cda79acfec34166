# breakup::samplers: counter-based random streams and distributions. Pure computation, unaware of engine.
breakup_module(samplers DEPS Eigen3::Eigen)
