# breakup::io: configuration, meshes, HDF5 and CSV files; turns files into engine/sampler specs.
breakup_module(io DEPS breakup::engine breakup::samplers tomlplusplus::tomlplusplus assimp::assimp hdf5::hdf5)
