// A run is a function of its State (engine/model.hpp): a State copied in the middle of a run, with the record
// written so far, and continued in a fresh Workspace (empty collision caches, a new Embree scene) writes the
// same run.h5, digest for digest (io::run_file_digest), as the run that was never interrupted. The copy is
// taken where the most carried state is live: the capsule held on the bay's wall by resting forces
// (BodyState::contact_force_F_N) and dopri5's last stage carried as the next first stage
// (State::last_stage_is_now; a copy that drops it writes another file).
#include <gtest/gtest.h>

#include <string>

#include "engine/model.hpp"
#include "engine/record.hpp"
#include "engine/simulation.hpp"
#include "io/case_file.hpp"
#include "io/run_file.hpp"
#include "tests/support/support.hpp"

namespace breakup {
namespace {

bool holds_resting_forces(const engine::State& state) {
  for (const engine::BodyState& body : state.bodies) {
    if (body.alive && !body.contact_force_F_N.isZero(0.0)) return true;
  }
  return false;
}

// Steps to the end and closes the record.
void run_to_end(const engine::Model& model, engine::State& state, engine::Workspace& workspace,
                engine::RunRecord& record) {
  while (record.status == engine::RunStatus::completed && !state.finished) {
    if (engine::step(model, state, workspace, record) == engine::StepOutcome::failed) break;
  }
  engine::finish_run(model, state, workspace, record);
}

TEST(ContinuedRun, AStateCopiedMidRunContinuesInAFreshWorkspaceToTheSameRunFile) {
  const auto case_path = test::source_dir() / "configs/examples/capsule_in_box.toml";
  const engine::Model model = engine::build_model(io::load_case(case_path));
  engine::State state = engine::initial_state(model);
  engine::Workspace workspace(model);
  engine::RunRecord record = engine::start_run(model, state, workspace);

  // On to a step after which the capsule is held and the last stage carried, past the first 100 contact
  // steps (the capsule resting on the wall it was pressed against, not its first touch).
  int steps = 0;
  while (!(holds_resting_forces(state) && state.last_stage_is_now &&
           state.counters.collisions.contact_steps > 100)) {
    ASSERT_NE(engine::step(model, state, workspace, record), engine::StepOutcome::failed) << record.message;
    ASSERT_FALSE(state.finished) << "the capsule never came to rest on the bay";
    ++steps;
  }
  const engine::State copy_state = state;
  const engine::RunRecord copy_record = record;

  run_to_end(model, state, workspace, record);
  ASSERT_EQ(record.status, engine::RunStatus::completed) << record.message;

  engine::State continued = copy_state;
  engine::RunRecord continued_record = copy_record;
  engine::Workspace fresh(model);
  run_to_end(model, continued, fresh, continued_record);

  const auto dir = test::fresh_temp_dir("continued_run");
  io::RunFileMetadata meta;
  meta.case_name = "capsule_in_box";
  meta.case_path = case_path.string();
  meta.code_version = "test";
  io::write_run_file(dir / "uninterrupted.h5", record, meta);
  io::write_run_file(dir / "continued.h5", continued_record, meta);
  EXPECT_EQ(io::run_file_digest(dir / "continued.h5"), io::run_file_digest(dir / "uninterrupted.h5"))
      << "copied after step " << steps << " at t = " << copy_state.t_s << " s";
  EXPECT_GT(record.counters.steps_accepted, copy_state.counters.steps_accepted);  // it did go on
}

}  // namespace
}  // namespace breakup
