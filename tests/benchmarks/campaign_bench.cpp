// Campaign farm and store costs (issue 5 §7): driver work per run, 2-worker speed-up of CPU-bound runs, merge
// time of 1,000 runs, driver memory against N. Run by hand: build/<dir>/tests/benchmarks/campaign_bench
#include <benchmark/benchmark.h>
#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "campaign/farm.hpp"
#include "campaign/plan.hpp"
#include "engine/record.hpp"
#include "io/campaign_store.hpp"
#include "io/run_file.hpp"

namespace {

using namespace breakup;
namespace fs = std::filesystem;

fs::path source_dir() {
  const char* dir = std::getenv("BREAKUP_SOURCE_DIR");
  return dir != nullptr ? fs::path(dir) : fs::path(__FILE__).parent_path().parent_path().parent_path();
}

fs::path breakup_binary() {
  return fs::read_symlink("/proc/self/exe").parent_path().parent_path().parent_path() / "campaign/breakup";
}

fs::path fresh_dir(const std::string& tag) {
  const fs::path dir =
      fs::temp_directory_path() / ("breakup_bench_" + tag + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

/// A campaign of `runs` runs of `case_file` (one uniform density factor).
fs::path write_campaign(const fs::path& folder, const fs::path& case_file, std::uint64_t runs) {
  const fs::path path = folder / "campaign.toml";
  std::ofstream(path) << "case = \"" << case_file.string() << "\"\nruns = " << runs
                      << "\nseed = 5\ndesign = \"monte_carlo\"\n[[parameter]]\nname = \"density_factor\"\n"
                         "target = \"environment.density_factor\"\n"
                         "distribution = { uniform = { low = 0.8, high = 1.2 } }\n";
  return path;
}

/// A completed synthetic run: `bodies` bodies of `samples` rows each, one termination event.
engine::RunRecord synthetic_run(std::uint64_t run_id, std::size_t bodies, std::size_t samples) {
  engine::RunRecord record;
  for (std::size_t b = 0; b < bodies; ++b) {
    engine::BodyTrack track{"body" + std::to_string(b), {}, {}};
    track.rows.resize(samples * engine::body_sample_width());
    for (std::size_t i = 0; i < track.rows.size(); ++i)
      track.rows[i] = static_cast<double>(i % 977) + 1e-3 * static_cast<double>(run_id);
    for (std::size_t row = 0; row < samples; ++row)
      track.rows[row * engine::body_sample_width()] = 0.5 * static_cast<double>(row);  // t_s
    record.bodies.push_back(std::move(track));
  }
  record.events.push_back({0.5 * static_cast<double>(samples), 63000.0, "termination", "body0", "altitude"});
  return record;
}

io::CampaignPaths planned_directory(const std::string& tag, std::uint64_t runs) {
  const fs::path folder = fresh_dir(tag);
  const fs::path campaign =
      write_campaign(folder, source_dir() / "configs/examples/point_mass_short.toml", runs);
  const io::CampaignPaths paths{folder / "out"};
  campaign::plan_directory(campaign, paths);
  return paths;
}

void write_synthetic_runs(const io::CampaignPaths& paths, std::uint64_t runs, std::size_t bodies,
                          std::size_t samples) {
  io::RunFileMetadata meta;
  meta.campaign_seed = 5;
  for (std::uint64_t k = 0; k < runs; ++k) {
    meta.run_id = static_cast<std::int64_t>(k);
    io::write_run_file(paths.run_file(k), synthetic_run(k, bodies, samples), meta);
  }
}

// Merge of 1,000 runs of 2 bodies x 731 samples (365 s at 0.5 s, the ATV-3 flight): target < 10 s.
void BM_MergeThousandRuns(benchmark::State& state) {
  const io::CampaignPaths paths = planned_directory("merge", 1000);
  write_synthetic_runs(paths, 1000, 2, 731);
  for (auto _ : state) benchmark::DoNotOptimize(io::merge_campaign(paths, "bench"));
  state.counters["campaign_h5_MiB"] = static_cast<double>(fs::file_size(paths.store())) / (1024.0 * 1024.0);
  fs::remove_all(paths.root.parent_path());
}
BENCHMARK(BM_MergeThousandRuns)->Unit(benchmark::kSecond)->Iterations(1);

/// A backend that "runs" an attempt by writing its synthetic run file in-process: isolates the driver's own
/// work.
class InProcessBackend final : public campaign::Backend {
 public:
  double worker_s = 0.0;  ///< [s] spent writing run files (the workers' share)
  void run(campaign::Dispatcher& dispatcher) override {
    io::RunFileMetadata meta;
    meta.campaign_seed = 5;
    while (const std::optional<campaign::Attempt> attempt = dispatcher.next()) {
      dispatcher.started(*attempt, 0);
      const auto start = std::chrono::steady_clock::now();
      meta.run_id = static_cast<std::int64_t>(attempt->run_id);
      io::write_run_file(dispatcher.paths().run_file(attempt->run_id), synthetic_run(attempt->run_id, 1, 10),
                         meta);
      worker_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      dispatcher.ended(*attempt, campaign::AttemptEnd{campaign::AttemptEnd::Kind::exited, 0, 0.01});
    }
  }
};

long max_rss_kb() {
  rusage usage{};
  ::getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss;
}

// The driver's own work per run (dispatch, journal with fsync, run-file check, bookkeeping), without process
// spawning: target < 5 ms. The max-RSS growth during dispatch shows the driver's memory does not grow with N.
void BM_DriverPerRun(benchmark::State& state) {
  const auto runs = static_cast<std::uint64_t>(state.range(0));
  for (auto _ : state) {
    state.PauseTiming();
    const io::CampaignPaths paths = planned_directory("driver", runs);
    const io::CampaignManifest manifest = io::read_manifest(paths);
    campaign::FarmSettings settings;
    settings.workers = 1;
    campaign::Dispatcher dispatcher(paths, manifest, 5, settings);
    dispatcher.scan();
    InProcessBackend backend;
    const long rss_before = max_rss_kb();
    state.ResumeTiming();
    const auto start = std::chrono::steady_clock::now();
    backend.run(dispatcher);
    const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    state.PauseTiming();
    state.counters["driver_ms_per_run"] = 1e3 * (total - backend.worker_s) / static_cast<double>(runs);
    state.counters["max_rss_growth_kB"] = static_cast<double>(max_rss_kb() - rss_before);
    fs::remove_all(paths.root.parent_path());
    state.ResumeTiming();
  }
}
BENCHMARK(BM_DriverPerRun)->Arg(200)->Arg(2000)->Unit(benchmark::kMillisecond)->Iterations(1);

/// Wall time of a real `breakup campaign` with `workers` workers; progress.json gives the driver's CPU time.
double campaign_wall_s(const fs::path& campaign, const fs::path& out, int workers, double* driver_cpu_s) {
  const std::string command = breakup_binary().string() + " campaign " + campaign.string() + " -o " +
                              out.string() + " --workers " + std::to_string(workers) + " > /dev/null";
  const auto start = std::chrono::steady_clock::now();
  if (std::system(command.c_str()) != 0) return -1.0;
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::ifstream progress(out / "progress.json");
  std::string line;
  while (std::getline(progress, line))
    if (line.find("driver_cpu_s") != std::string::npos)
      *driver_cpu_s = std::stod(line.substr(line.find(':') + 1));
  return wall;
}

/// [s] sum of the attempts' own wall times recorded in a campaign journal ("end" lines, field 5).
double journal_run_s(const fs::path& out) {
  std::ifstream journal(out / "journal");
  double total = 0.0;
  for (std::string line; std::getline(journal, line);) {
    if (line.rfind("end\t", 0) != 0) continue;
    std::size_t field = 0;
    for (int tab = 0; tab < 4 && field != std::string::npos; ++tab) field = line.find('\t', field + 1);
    if (field != std::string::npos) total += std::stod(line.substr(field + 1));
  }
  return total;
}

// CPU-bound runs (the full panel-method flight of configs/examples/sphere.toml, about 0.9 s each in a release
// build) on 1 and 2 workers: target speed-up >= 1.9 on 2 otherwise idle cores. Argument: runs. The fixed
// costs of a campaign (start-up, plan, merge) are serial, and the last run leaves one worker idle for about
// half a run, so few runs understate the speed-up of a real campaign. This VM's speed drifts by up to 20 %
// between campaigns a minute apart (two 32-run campaigns measured 0.88 and 0.73 s per run), so the two worker
// counts alternate three times and the fastest of each is used; `farm_efficiency` (summed run wall times over
// workers x campaign wall time) does not depend on the drift: 1 means no farm overhead at all.
void BM_FarmSpeedUp(benchmark::State& state) {
  const auto runs = static_cast<int>(state.range(0));
  constexpr int kRepeats = 3;
  const fs::path folder = fresh_dir("speedup");
  const fs::path campaign =
      write_campaign(folder, source_dir() / "configs/examples/sphere.toml", static_cast<std::uint64_t>(runs));
  for (auto _ : state) {
    double best[3] = {0.0, 1e300, 1e300};  // indexed by worker count
    double efficiency[3] = {0.0, 0.0, 0.0};
    double cpu2 = 0.0;
    for (int repeat = 0; repeat < kRepeats; ++repeat) {
      for (int workers = 1; workers <= 2; ++workers) {
        const fs::path out = folder / ("w" + std::to_string(workers) + "_" + std::to_string(repeat));
        double cpu = 0.0;
        const double wall = campaign_wall_s(campaign, out, workers, &cpu);
        if (wall < 0.0) {
          state.SkipWithError("breakup campaign failed (set BREAKUP_SOURCE_DIR to the source tree?)");
          return;
        }
        if (wall < best[workers]) {
          best[workers] = wall;
          efficiency[workers] = journal_run_s(out) / (workers * wall);
          if (workers == 2) cpu2 = cpu;
        }
        fs::remove_all(out);
      }
    }
    state.counters["wall_1_worker_s"] = best[1];
    state.counters["wall_2_workers_s"] = best[2];
    state.counters["speed_up"] = best[1] / best[2];
    state.counters["farm_efficiency_1_worker"] = efficiency[1];
    state.counters["farm_efficiency_2_workers"] = efficiency[2];
    state.counters["driver_cpu_ms_per_run"] = 1e3 * cpu2 / runs;
  }
  fs::remove_all(folder);
}
BENCHMARK(BM_FarmSpeedUp)->ArgName("runs")->Arg(32)->Arg(64)->Unit(benchmark::kSecond)->Iterations(1);

}  // namespace
