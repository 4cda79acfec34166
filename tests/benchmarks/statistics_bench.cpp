// `breakup report` statistics for synthetic campaigns of ATV-3-like size (30 bodies, 730 samples of 0.5 s,
// the DESIGN.md grids: 731 time points, 281 altitude points, the study's five time bins, one body pair, 90
// scalars, 4 input groups). Target (issue 6): 1,000 runs under 30 s on 2 cores, memory bounded independent
// of N. ReportStatistics1000Runs times compute_statistics in process; BreakupReport/N runs `breakup report
// DIR --no-figures` as a child for N = 250, 500, 1000 and reports its peak RSS and CPU time (wait4). Figures
// (report.py) not included.
#include <benchmark/benchmark.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>
#include <vector>

#include "engine/record.hpp"
#include "io/hdf5.hpp"
#include "samplers/samplers.hpp"
#include "statistics/report.hpp"

namespace {

namespace fs = std::filesystem;
using breakup::io::H5Group;

constexpr std::size_t kBodies = 30;
constexpr std::size_t kSamples = 730;

const char* kCampaignText = R"([statistics]
time_grid_s = { start = 0.0, stop = 365.0, step = 0.5 }
altitude_grid_km = { start = 130.0, stop = 60.0, step = -0.25 }
time_bins_s = [282.92, 299.29, 315.58, 331.87, 348.16, 364.45]
pairs = [["body_00", "body_01"]]
)";

std::string body_name(std::size_t b) {
  return "body_" + std::string(b < 10 ? "0" : "") + std::to_string(b);
}

/// The synthetic campaign of `run_count` runs, written once to the temporary directory and reused.
fs::path build_campaign(std::size_t run_count) {
  const fs::path directory =
      fs::temp_directory_path() / ("breakup_statistics_bench_" + std::to_string(run_count));
  if (fs::exists(directory / "complete")) return directory;  // reuse the synthetic file of an earlier run
  fs::remove_all(directory);
  fs::create_directories(directory);
  breakup::io::H5File file = breakup::io::H5File::create(directory / "campaign.h5");
  {
    const H5Group root = file.root();
    root.write_attribute("schema_version", std::int32_t{1});
    root.write_attribute("seed", std::uint64_t{1});
    root.write_attribute("run_count", static_cast<std::int64_t>(run_count));
    root.write_attribute("campaign_text", kCampaignText);
    const H5Group runs = root.create_group("runs");
    runs.write_dataset("status", std::vector<std::int32_t>(run_count, 0), {run_count, 0});
    runs.write_dataset("wall_s", std::vector<double>(run_count, 60.0), {run_count, 0});
    const H5Group standard = root.create_group("inputs_standard");
    const H5Group scalars = root.create_group("scalars");
    std::vector<double> z(run_count), u3(3 * run_count), z3(3 * run_count), rho(run_count);
    for (std::size_t k = 0; k < run_count; ++k) {
      const breakup::samplers::Stream stream(1, k, 9);
      z[k] = breakup::samplers::inverse_normal_cdf(stream.uniform01(0));
      for (std::size_t c = 0; c < 3; ++c) {
        u3[3 * k + c] = stream.uniform01(1 + c);
        z3[3 * k + c] = breakup::samplers::inverse_normal_cdf(stream.uniform01(4 + c));
      }
      rho[k] = stream.uniform01(7);
    }
    standard.write_dataset("rebr_separation", z, {run_count, 0});
    standard.write_dataset("initial_attitude", u3, {run_count, 3});
    standard.write_dataset("initial_rotation_rate", z3, {run_count, 3});
    standard.write_dataset("density_factor", rho, {run_count, 0});
    const H5Group bodies = root.create_group("bodies");
    std::vector<std::int64_t> offsets(run_count + 1);
    for (std::size_t k = 0; k <= run_count; ++k) offsets[k] = static_cast<std::int64_t>(k * kSamples);
    for (std::size_t b = 0; b < kBodies; ++b) {
      std::vector<std::vector<double>> columns(breakup::engine::kBodySampleFields.size());
      std::vector<double> peak(run_count), heat(run_count), final_h(run_count);
      for (std::size_t k = 0; k < run_count; ++k) {
        const double phase = 0.001 * static_cast<double>((k * 7919 + b * 104729) % 6283);
        const double rate = 0.2 + 0.05 * z3[3 * k] + 0.01 * static_cast<double>(b);
        peak[k] = rate;
        heat[k] = 1e5 * (1.0 + 0.1 * z[k]);
        for (std::size_t i = 0; i < kSamples; ++i) {
          const double t = 0.5 * static_cast<double>(i);
          const double h = 120000.0 - 160.0 * t * (1.0 + 0.02 * z[k]);
          const double angle = rate * t + phase;
          const double c = std::cos(0.5 * angle), s = std::sin(0.5 * angle);
          const std::vector<std::vector<double>> row{
              {t},
              {h},
              {-21.0 + 0.01 * t},
              {-174.0 + 0.02 * t},
              {7500.0 - 5.0 * t},
              {6.4e6 + h, 1e3 * t, 10.0 * static_cast<double>(b)},
              {-160.0, 7500.0 - 5.0 * t, 0.1 * std::sin(angle)},
              {c, s * 0.6, s * 0.8, 0.0},
              {rate * std::cos(angle), rate * std::sin(angle), 0.01 * z3[3 * k + 2]},
              {20.0},
              {0.01},
              {1000.0 + t},
              {100.0 + t},
              {heat[k] * std::exp(-t / 200.0)},
              {2.0 * heat[k]},
              {300.0 + t},
              {4.0},
              {0.0}};
          for (std::size_t f = 0; f < row.size(); ++f)
            columns[f].insert(columns[f].end(), row[f].begin(), row[f].end());
        }
        final_h[k] = 120000.0 - 160.0 * 364.5 * (1.0 + 0.02 * z[k]);
      }
      const H5Group body = bodies.create_group(body_name(b));
      for (std::size_t f = 0; f < breakup::engine::kBodySampleFields.size(); ++f) {
        const auto width = static_cast<std::size_t>(breakup::engine::kBodySampleFields[f].width);
        body.write_dataset(breakup::engine::kBodySampleFields[f].name, columns[f],
                           {run_count * kSamples, width == 1 ? 0 : width});
      }
      body.write_dataset("run_offset", offsets, {run_count + 1, 0});
      scalars.write_dataset("peak_omega_rad_s__" + body_name(b), peak, {run_count, 0});
      scalars.write_dataset("peak_heat_flux_W_m2__" + body_name(b), heat, {run_count, 0});
      scalars.write_dataset("final_altitude_m__" + body_name(b), final_h, {run_count, 0});
    }
  }
  file.close();
  std::ofstream(directory / "complete") << "synthetic campaign of statistics_bench\n";
  return directory;
}

void ReportStatistics1000Runs(benchmark::State& state) {
  static const fs::path directory = build_campaign(1000);
  breakup::statistics::ReportOptions options;
  options.directory = directory;
  for (auto _ : state) {
    const auto summary = breakup::statistics::compute_statistics(options);
    benchmark::DoNotOptimize(summary.bodies);
  }
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  state.counters["peak_rss_MiB"] = static_cast<double>(usage.ru_maxrss) / 1024.0;
}
BENCHMARK(ReportStatistics1000Runs)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

extern "C" char** environ;

void BreakupReport(benchmark::State& state) {
  const fs::path directory = build_campaign(static_cast<std::size_t>(state.range(0)));
  // the build tree's campaign/breakup, beside tests/benchmarks/
  const std::string binary =
      (fs::read_symlink("/proc/self/exe").parent_path().parent_path().parent_path() / "campaign/breakup")
          .string();
  std::vector<std::string> arguments{binary, "report", directory.string(), "--no-figures"};
  std::vector<char*> argv;
  for (std::string& argument : arguments) argv.push_back(argument.data());
  argv.push_back(nullptr);
  rusage usage{};
  for (auto _ : state) {
    pid_t pid = 0;
    if (posix_spawn(&pid, binary.c_str(), nullptr, nullptr, argv.data(), environ) != 0) {
      state.SkipWithError("cannot start breakup");
      return;
    }
    int status = 0;
    if (wait4(pid, &status, 0, &usage) != pid || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
      state.SkipWithError("breakup report failed");
      return;
    }
  }
  state.counters["peak_rss_MiB"] = static_cast<double>(usage.ru_maxrss) / 1024.0;
  // user + system CPU of the child: steadier than wall time on a machine shared with other jobs
  const auto seconds = [](const timeval& t) {
    return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec);
  };
  state.counters["cpu_s"] = seconds(usage.ru_utime) + seconds(usage.ru_stime);
  state.counters["runs"] = static_cast<double>(state.range(0));
}
BENCHMARK(BreakupReport)
    ->Arg(250)
    ->Arg(500)
    ->Arg(1000)
    ->Iterations(1)
    ->Unit(benchmark::kSecond)
    ->UseRealTime();

}  // namespace
