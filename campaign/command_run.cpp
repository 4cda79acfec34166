// `breakup run CASE -o DIR`: one deterministic run, written to DIR/run.h5, with a one-screen summary.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "campaign/campaign.hpp"
#include "campaign/cli_common.hpp"
#include "campaign/json.hpp"
#include "campaign/plan.hpp"
#include "engine/engine.hpp"
#include "io/campaign_store.hpp"
#include "io/io.hpp"

namespace breakup::campaign {

namespace po = boost::program_options;
namespace fs = std::filesystem;

namespace {

double peak_of(const engine::BodyTrack& track, std::string_view field, bool vector_norm = false) {
  const std::size_t width = engine::body_sample_width();
  const std::size_t offset = engine::body_sample_offset(field);
  double peak = 0.0;
  for (std::size_t row = 0; row < track.sample_count(); ++row) {
    const double* v = track.rows.data() + row * width + offset;
    peak = std::max(peak, vector_norm ? std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]) : v[0]);
  }
  return peak;
}

double last_of(const engine::BodyTrack& track, std::string_view field) {
  return track
      .rows[(track.sample_count() - 1) * engine::body_sample_width() + engine::body_sample_offset(field)];
}

void print_run_summary(const engine::CaseSpec& spec, const engine::RunRecord& record,
                       const fs::path& output) {
  std::printf("case      %s (%s)\n", spec.name.c_str(), spec.source_path.c_str());
  std::printf("status    %s%s%s\n", std::string(engine::to_string(record.status)).c_str(),
              record.message.empty() ? "" : ": ", record.message.c_str());
  std::printf(
      "steps     %llu accepted, %llu rejected; %llu aero evaluations, %llu shadow rays (%llu traced by "
      "Embree, %llu answered by self-hit proofs); %.3f s wall\n",
      static_cast<unsigned long long>(record.counters.steps_accepted),
      static_cast<unsigned long long>(record.counters.steps_rejected),
      static_cast<unsigned long long>(record.counters.aero_evaluations),
      static_cast<unsigned long long>(record.counters.shadow_rays),
      static_cast<unsigned long long>(record.counters.shadow_rays_traced),
      static_cast<unsigned long long>(record.counters.shadow_rays_proved), record.wall_time_s);
  std::printf(
      "time      aero %.3f s, shadowing %.3f s, collisions %.3f s, the rest (integration, events, "
      "output) %.3f s\n",
      record.phase_times.aero_s, record.phase_times.shadow_s, record.phase_times.collision_s,
      record.wall_time_s - record.phase_times.aero_s - record.phase_times.shadow_s -
          record.phase_times.collision_s);
  const engine::RunCounters& c = record.counters;
  std::printf(
      "contacts  %llu steps with contacts (%llu points), %llu cut to land on a first contact, %llu holding "
      "resting forces; deepest penetration %.3g m, largest PGS residual %.3g m/s\n",
      static_cast<unsigned long long>(c.contact_steps), static_cast<unsigned long long>(c.contacts),
      static_cast<unsigned long long>(c.toi_limited_steps), static_cast<unsigned long long>(c.resting_steps),
      c.max_penetration_m, c.pgs_max_residual_m_s);
  const engine::Interpenetration& deepest = record.deepest;
  if (deepest.depth_m > 0.0) {
    std::printf(
        "inside    deepest interpenetration %.4g m (limit %.4g m): %s inside %s (component %s) at t = %.3f "
        "s; "
        "%zu findings deeper than the skin (/interpenetration) in %llu checks\n",
        deepest.depth_m, spec.collision.max_interpenetration_m, deepest.body_inside.c_str(),
        deepest.body_solid.c_str(), deepest.component_solid.c_str(), deepest.t_s,
        record.interpenetrations.size(), static_cast<unsigned long long>(c.interpenetration_checks));
  } else {
    std::printf(
        "inside    deepest interpenetration 0 m (limit %.4g m): no body inside another in %llu checks\n",
        spec.collision.max_interpenetration_m, static_cast<unsigned long long>(c.interpenetration_checks));
  }
  std::printf("events\n");
  for (const engine::Event& event : record.events) {
    std::printf("  t = %9.3f s  h = %8.3f km  %-12s %-12s %s\n", event.t_s, event.altitude_m / 1000.0,
                event.kind.c_str(), event.body.c_str(), event.detail.c_str());
  }
  std::printf("bodies\n");
  for (const engine::BodyTrack& track : record.bodies) {
    if (track.sample_count() == 0) continue;
    std::printf("  %s: mass %.6g kg, %zu samples from t = %.3f s\n", track.name.c_str(),
                last_of(track, "mass_kg"), track.sample_count(), track.rows[0]);
    std::printf(
        "    peak |omega| %.4g deg/s, peak heat flux %.4g W/m^2 on a panel (%.4g W/m^2 stagnation, "
        "unshadowed), peak temperature %.1f K\n",
        peak_of(track, "omega_B_rad_s", true) / kRadPerDeg, peak_of(track, "heat_flux_max_W_m2"),
        peak_of(track, "heat_flux_stag_W_m2"), peak_of(track, "temperature_K"));
    std::printf(
        "    final: t %.3f s, altitude %.4f km, lat %.4f deg, lon %.4f deg, speed %.2f m/s, Mach %.2f, %.1f "
        "K\n",
        last_of(track, "t_s"), last_of(track, "altitude_m") / 1000.0, last_of(track, "latitude_deg"),
        last_of(track, "longitude_deg"), last_of(track, "speed_m_s"), last_of(track, "mach"),
        last_of(track, "temperature_K"));
    // The budgets' largest residual (docs/output.md): what no source explains, relative to the terms.
    const engine::TrackBudgetCheck budgets = engine::check_budgets(track);
    const auto [part, worst] = budgets.worst();
    std::printf(
        "    budget residual: translation %.1e, rotation %.1e, angular momentum %.1e; largest (%.*s) at "
        "t %.3f s%s%.*s\n",
        budgets.translation.relative, budgets.rotation.relative, budgets.angular_momentum.relative,
        static_cast<int>(part.size()), part.data(), worst->t_s,
        worst->source.empty() ? "" : ", most changed: ", static_cast<int>(worst->source.size()),
        worst->source.data());
  }
  std::printf("output    %s\n", (output / "run.h5").c_str());
}

/// A progress line on stderr: flight time, and the altitude of the bodies recorded last (the living ones).
void print_run_progress(const engine::State& state, const engine::RunRecord& record, double wall_s) {
  const std::size_t width = engine::body_sample_width();
  const std::size_t t_at = engine::body_sample_offset("t_s");
  const std::size_t h_at = engine::body_sample_offset("altitude_m");
  double latest = -1.0, low = 0.0, high = 0.0;
  std::size_t living = 0;
  for (const engine::BodyTrack& track : record.bodies) {
    if (track.sample_count() == 0) continue;
    const double* row = track.rows.data() + (track.sample_count() - 1) * width;
    if (row[t_at] > latest) {
      latest = row[t_at];
      living = 0;
    }
    if (row[t_at] < latest) continue;
    low = living == 0 ? row[h_at] : std::min(low, row[h_at]);
    high = living == 0 ? row[h_at] : std::max(high, row[h_at]);
    ++living;
  }
  if (living == 0) {
    std::fprintf(stderr, "run       t = %.1f s, wall %.0f s\n", state.t_s, wall_s);
  } else if (living == 1) {
    std::fprintf(stderr, "run       t = %.1f s, altitude %.2f km (sample at %.1f s), wall %.0f s\n",
                 state.t_s, high / 1000.0, latest, wall_s);
  } else {
    std::fprintf(
        stderr,
        "run       t = %.1f s, altitude %.2f .. %.2f km over %zu bodies (sample at %.1f s), wall %.0f s\n",
        state.t_s, low / 1000.0, high / 1000.0, living, latest, wall_s);
  }
  std::fflush(stderr);
}

}  // namespace

int command_run(const std::vector<std::string>& args) {
  po::options_description options("breakup run options");
  std::string case_file, output, from_campaign;
  std::uint64_t run_id = 0;
  bool force = false, quiet = false;
  double progress_s = 5.0;
  options.add_options()("case", po::value(&case_file)->required(), "case file (TOML)")(
      "output,o", po::value(&output)->required(), "output directory (gets run.h5)")(
      "force", po::bool_switch(&force), "overwrite a non-empty output directory")(
      "quiet,q", po::bool_switch(&quiet), "no progress lines on stderr")(
      "progress-interval", po::value(&progress_s)->default_value(5.0, "5"),
      "[s] of wall time between progress lines (flight time, altitude) on stderr, 0 = none")(
      "from-campaign", po::value(&from_campaign),
      "fly run --run-id of this campaign directory (CASE must be the campaign's case file)")(
      "run-id", po::value(&run_id), "run of --from-campaign to reproduce");
  po::positional_options_description positional;
  positional.add("case", 1);
  po::variables_map values;
  if (!parse_options("run", "CASE -o DIR [--force] [--quiet] [--from-campaign DIR --run-id K]", options,
                     positional, args, values))
    return kExitOk;
  if (!(progress_s >= 0.0)) throw UsageError("--progress-interval must be >= 0");
  if (quiet) progress_s = 0.0;

  std::vector<io::CaseOverride> overrides;
  io::RunFileMetadata metadata;
  if (!from_campaign.empty()) {
    if (values.count("run-id") == 0) throw UsageError("breakup run: --from-campaign needs --run-id");
    const io::CampaignPaths campaign{fs::absolute(from_campaign)};
    const io::CampaignManifest manifest = io::read_manifest(campaign);
    const io::CampaignSpec campaign_spec = io::stored_campaign(campaign, manifest);
    if (io::sha256_hex(io::read_text_file(case_file)) != manifest.case_sha256)
      throw UsageError(case_file + ": not the case file of campaign " + campaign.root.string() +
                       " (SHA-256 differs)");
    if (run_id >= campaign_spec.run_count)
      throw UsageError("--run-id " + std::to_string(run_id) + ": the campaign has runs 0.." +
                       std::to_string(campaign_spec.run_count - 1));
    overrides = run_overrides(campaign_spec, run_id);
    metadata.campaign_seed = campaign_spec.seed;
    metadata.run_id = static_cast<std::int64_t>(run_id);
  }
  const engine::CaseSpec spec = io::load_case(case_file, overrides);
  check_output_directory(output, force);
  const engine::Model model = engine::build_model(spec);
  engine::State state = engine::initial_state(model);
  engine::Workspace workspace(model);
  const auto start = std::chrono::steady_clock::now();
  // engine::run's loop, with a progress line every progress_s of wall time between steps (the steps and
  // their results are those of engine::run).
  engine::RunRecord record = engine::start_run(model, state, workspace);
  auto last_line = start;
  while (record.status == engine::RunStatus::completed && !state.finished) {
    if (engine::step(model, state, workspace, record) == engine::StepOutcome::failed) break;
    if (progress_s > 0.0) {
      const auto now = std::chrono::steady_clock::now();
      if (std::chrono::duration<double>(now - last_line).count() >= progress_s) {
        last_line = now;
        print_run_progress(state, record, std::chrono::duration<double>(now - start).count());
      }
    }
  }
  engine::finish_run(model, state, workspace, record);
  record.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  fs::create_directories(output);
  metadata.case_name = spec.name;
  // Absolute, so that export-vtk finds the case's materials and meshes from any folder.
  metadata.case_path = fs::absolute(spec.source_path).lexically_normal().string();
  metadata.case_text = spec.source_text;
  metadata.code_version = version();
  io::write_run_file(fs::path(output) / "run.h5", record, metadata);
  print_run_summary(spec, record, output);
  return record.status == engine::RunStatus::completed ? kExitOk : kExitRunFailed;
}

}  // namespace breakup::campaign
