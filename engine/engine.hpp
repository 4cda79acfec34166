#pragma once
// breakup::engine: the physics of one deterministic run. The one header other modules include.
#include "engine/aerothermo.hpp"
#include "engine/atmosphere.hpp"
#include "engine/frames.hpp"
#include "engine/gas.hpp"
#include "engine/mesh.hpp"
#include "engine/model.hpp"
#include "engine/primitives.hpp"
#include "engine/record.hpp"
#include "engine/shadow.hpp"
#include "engine/simulation.hpp"
#include "engine/spec.hpp"
#include "engine/thermal.hpp"
