#pragma once
// breakup::io: files in, typed specs out; results out to HDF5, CSV and VTK. The one header other modules
// include.
#include "io/aero_sweep.hpp"
#include "io/atmosphere_file.hpp"
#include "io/case_file.hpp"
#include "io/csv.hpp"
#include "io/errors.hpp"
#include "io/mesh_file.hpp"
#include "io/run_file.hpp"
#include "io/vtk.hpp"
