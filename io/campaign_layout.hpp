#pragma once
// The layout of DIR/campaign.h5 (docs/campaign.md, docs/statistics.md): every group, dataset and attribute
// name of the file, for its writers (io/campaign_store.cpp for the store, statistics/report.cpp for /stats)
// and its readers (io::export_csv, breakup report and compare in statistics/). The per-body track columns
// are the run file's fields, engine::kBodySampleFields. scripts/report.py, tests/campaign/read_campaign.py
// and tests/statistics/check_stats.py read the same names in Python.
#include <string_view>

namespace breakup::io::campaign_layout {

/// DIR/campaign.h5
inline constexpr std::string_view kFileName = "campaign.h5";

/// Attribute of datasets and groups: the SI unit string ("1" when dimensionless).
inline constexpr std::string_view kUnit = "unit";

/// Root attributes.
namespace root {
inline constexpr std::string_view kSchemaVersion = "schema_version";  ///< int32, io::kCampaignSchemaVersion
inline constexpr std::string_view kSeed = "seed";                     ///< uint64
inline constexpr std::string_view kRng = "rng";
inline constexpr std::string_view kDesign = "design";
inline constexpr std::string_view kRunCount = "run_count";  ///< int64 N
inline constexpr std::string_view kCampaignText = "campaign_text";
inline constexpr std::string_view kCampaignSha256 = "campaign_sha256";
inline constexpr std::string_view kCaseText = "case_text";
inline constexpr std::string_view kCaseSha256 = "case_sha256";
inline constexpr std::string_view kCodeVersion = "code_version";
inline constexpr std::string_view kCampaignName = "campaign_name";
}  // namespace root

/// /runs: one entry per run id 0..N-1.
namespace runs {
inline constexpr std::string_view kGroup = "runs";
inline constexpr std::string_view kRunId = "run_id";
inline constexpr std::string_view kStatus = "status";      ///< int32 io::RunOutcome
inline constexpr std::string_view kStatusCodes = "codes";  ///< attribute of kStatus: io::run_outcome_codes()
inline constexpr std::string_view kAttempts = "attempts";
inline constexpr std::string_view kWallTime = "wall_s";
inline constexpr std::string_view kMessage = "message";
inline constexpr std::string_view kMaxInterpenetration = "max_interpenetration_m";
inline constexpr std::string_view kDeepestTime = "deepest_interpenetration_t_s";
inline constexpr std::string_view kDeepestBodyInside = "deepest_interpenetration_body_inside";
inline constexpr std::string_view kDeepestBodySolid = "deepest_interpenetration_body_solid";
inline constexpr std::string_view kBudgetResidual = "budget_residual";  ///< engine::check_budgets' largest
inline constexpr std::string_view kBudgetResidualBody = "budget_residual_body";
inline constexpr std::string_view kBudgetResidualWhere = "budget_residual_where";
}  // namespace runs

/// /inputs/<parameter> (physical values) and /inputs_standard/<parameter> (standard-space draws).
namespace inputs {
inline constexpr std::string_view kGroup = "inputs";
inline constexpr std::string_view kStandardGroup = "inputs_standard";
inline constexpr std::string_view kTarget = "target";  ///< attribute of /inputs/<parameter>
}  // namespace inputs

/// /bodies/<body>/<field> (fields of engine::kBodySampleFields) and /bodies/<body>/run_offset.
namespace bodies {
inline constexpr std::string_view kGroup = "bodies";
inline constexpr std::string_view kRunOffset = "run_offset";     ///< [N+1] int64
inline constexpr std::string_view kDescription = "description";  ///< attribute of a field
}  // namespace bodies

/// /events: every event of every run with a run file, in run-id order.
namespace events {
inline constexpr std::string_view kGroup = "events";
inline constexpr std::string_view kRunId = "run_id";
inline constexpr std::string_view kTime = "t_s";
inline constexpr std::string_view kAltitude = "altitude_m";
inline constexpr std::string_view kKind = "kind";
inline constexpr std::string_view kBody = "body";
inline constexpr std::string_view kDetail = "detail";
}  // namespace events

/// /scalars/<name>: per-run results of completed runs.
namespace scalars {
inline constexpr std::string_view kGroup = "scalars";
}  // namespace scalars

/// /stats: written by `breakup report` (statistics::compute_statistics), read by scripts/report.py.
namespace stats {
inline constexpr std::string_view kGroup = "stats";
// attributes of /stats
inline constexpr std::string_view kSchemaVersion = "schema_version";
inline constexpr std::string_view kPercentileDefinition = "percentile_definition";
inline constexpr std::string_view kRunCount = "run_count";
inline constexpr std::string_view kCompletedRuns = "completed_runs";
inline constexpr std::string_view kComplete = "complete";
// datasets of /stats
inline constexpr std::string_view kBandProbabilities = "band_probabilities";
inline constexpr std::string_view kTimeGrid = "time_grid_s";
inline constexpr std::string_view kAltitudeGrid = "altitude_grid_m";
inline constexpr std::string_view kTimeBinEdges = "time_bin_edges_s";
inline constexpr std::string_view kSupportMinimumRuns = "support_minimum_runs";

/// A band series group (bands/<body>/{time,altitude}/<quantity>, pairs/<a>__<b>/{time,altitude}/<quantity>).
namespace band {
inline constexpr std::string_view kTimeAxis = "time";
inline constexpr std::string_view kAltitudeAxis = "altitude";
inline constexpr std::string_view kLive = "live";
inline constexpr std::string_view kSupport = "support";
inline constexpr std::string_view kMean = "mean";
inline constexpr std::string_view kStd = "std";
inline constexpr std::string_view kMin = "min";
inline constexpr std::string_view kMax = "max";
inline constexpr std::string_view kPercentiles = "percentiles";
/// attribute of bands/component:X: the /bodies stitched into its track, ", " joined
inline constexpr std::string_view kStitchedBodies = "bodies";
}  // namespace band

/// bands/<track>/{time,altitude}/<quantity>, a track a body or component:X (docs/statistics.md)
inline constexpr std::string_view kBands = "bands";

/// pairs/<a>__<b>/{time,altitude}/<quantity>
namespace pairs {
inline constexpr std::string_view kGroup = "pairs";
inline constexpr std::string_view kSeparator = "__";
inline constexpr std::string_view kBodyA = "body_a";
inline constexpr std::string_view kBodyB = "body_b";
}  // namespace pairs

/// hist/<body>/<quantity>/...
namespace hist {
inline constexpr std::string_view kGroup = "hist";
inline constexpr std::string_view kCounts = "counts";
inline constexpr std::string_view kEdges = "edges";
inline constexpr std::string_view kUnderflow = "underflow";
inline constexpr std::string_view kOverflow = "overflow";
inline constexpr std::string_view kLiveSamples = "live_samples";
inline constexpr std::string_view kLiveRuns = "live_runs";
inline constexpr std::string_view kEndedBefore = "ended_before";
}  // namespace hist

/// failures: attributes only, and the status histogram.
namespace failures {
inline constexpr std::string_view kGroup = "failures";
inline constexpr std::string_view kRunsRan = "runs_ran";
inline constexpr std::string_view kRunsFailed = "runs_failed";
inline constexpr std::string_view kFraction = "fraction";
inline constexpr std::string_view kFractionLow = "fraction_low";
inline constexpr std::string_view kFractionHigh = "fraction_high";
inline constexpr std::string_view kConfidence = "confidence";
inline constexpr std::string_view kStatusCodes = "status_codes";
inline constexpr std::string_view kStatusCounts = "status_counts";
inline constexpr std::string_view kRunsFailedInterpenetration = "runs_failed_interpenetration";
inline constexpr std::string_view kDeepestDepth = "deepest_interpenetration_m";
inline constexpr std::string_view kDeepestRunId = "deepest_interpenetration_run_id";
inline constexpr std::string_view kDeepestTime = "deepest_interpenetration_t_s";
inline constexpr std::string_view kDeepestBodyInside = "deepest_interpenetration_body_inside";
inline constexpr std::string_view kDeepestBodySolid = "deepest_interpenetration_body_solid";
}  // namespace failures

/// scalars: one row per /scalars name.
namespace scalars {
inline constexpr std::string_view kGroup = "scalars";
inline constexpr std::string_view kConfidence = "confidence";
inline constexpr std::string_view kBootstrapResamples = "bootstrap_resamples";
inline constexpr std::string_view kNames = "names";
inline constexpr std::string_view kCount = "count";
inline constexpr std::string_view kMean = "mean";
inline constexpr std::string_view kMeanLow = "mean_low";
inline constexpr std::string_view kMeanHigh = "mean_high";
inline constexpr std::string_view kStd = "std";
inline constexpr std::string_view kStdLow = "std_low";
inline constexpr std::string_view kStdHigh = "std_high";
inline constexpr std::string_view kMin = "min";
inline constexpr std::string_view kMax = "max";
inline constexpr std::string_view kPercentiles = "percentiles";
inline constexpr std::string_view kPercentilesLow = "percentiles_low";
inline constexpr std::string_view kPercentilesHigh = "percentiles_high";
}  // namespace scalars

/// convergence/<scalar>/...
namespace convergence {
inline constexpr std::string_view kGroup = "convergence";
inline constexpr std::string_view kCount = "count";
inline constexpr std::string_view kMean = "mean";
inline constexpr std::string_view kStd = "std";
inline constexpr std::string_view kMeanHalfWidth = "mean_half_width";
inline constexpr std::string_view kMeanCov = "mean_cov";
}  // namespace convergence

/// sensitivity: scalars x input columns and scalars x input groups.
namespace sensitivity {
inline constexpr std::string_view kGroup = "sensitivity";
inline constexpr std::string_view kInputs = "inputs";  ///< attribute: what the inputs are
inline constexpr std::string_view kScalars = "scalars";
inline constexpr std::string_view kInputColumns = "input_columns";
inline constexpr std::string_view kGroups = "groups";
inline constexpr std::string_view kCount = "count";
inline constexpr std::string_view kSpearman = "spearman";
inline constexpr std::string_view kSobolBinned = "sobol_binned";
inline constexpr std::string_view kSobolRank = "sobol_rank";
inline constexpr std::string_view kSobolGroup = "sobol_group";
}  // namespace sensitivity

/// measured/<column>/...
namespace measured {
inline constexpr std::string_view kGroup = "measured";
inline constexpr std::string_view kSaturationLimit = "saturation_limit";  ///< attribute of the group
inline constexpr std::string_view kScore = "score";                       ///< attribute of the group
// attributes of a series
inline constexpr std::string_view kBody = "body";
inline constexpr std::string_view kQuantity = "quantity";
inline constexpr std::string_view kAxis = "axis";
inline constexpr std::string_view kPointsCompared = "points_compared";
inline constexpr std::string_view kLogLikelihood = "log_likelihood";
inline constexpr std::string_view kInsideSigmaPrefix = "inside_sigma_";            ///< + k, k = 1..3
inline constexpr std::string_view kInsidePercentilePrefix = "inside_percentile_";  ///< + k, k = 1..3
// datasets of a series
inline constexpr std::string_view kAbscissa = "abscissa";
inline constexpr std::string_view kValue = "value";
inline constexpr std::string_view kSaturated = "saturated";
inline constexpr std::string_view kLive = "live";
inline constexpr std::string_view kMean = "mean";
inline constexpr std::string_view kStd = "std";
inline constexpr std::string_view kPercentiles = "percentiles";
inline constexpr std::string_view kZ = "z";
inline constexpr std::string_view kPercentileRank = "percentile_rank";
inline constexpr std::string_view kLogScore = "log_score";
inline constexpr std::string_view kAbscissaEnd = "abscissa_end";  ///< end of a span row (= abscissa: a point)
inline constexpr std::string_view kLowerBound = "lower_bound";  ///< i32: 1 when the CSV states a lower bound
}  // namespace measured

/// The two-hypothesis result (docs/statistics.md "Two hypotheses of one campaign"): per measured column, per
/// hypothesis track, coverage and likelihood with bootstrap intervals, and the likelihood ratio.
namespace hypotheses {
inline constexpr std::string_view kGroup = "hypotheses";
// attributes of hypotheses/<column>
inline constexpr std::string_view kBodyA = "body_a";
inline constexpr std::string_view kBodyB = "body_b";
inline constexpr std::string_view kRowsCompared = "rows_compared";  ///< rows both hypotheses score
inline constexpr std::string_view kLogRatio = "log_ratio";          ///< ln L_A - ln L_B
inline constexpr std::string_view kLogRatioLow = "log_ratio_low";
inline constexpr std::string_view kLogRatioHigh = "log_ratio_high";
inline constexpr std::string_view kLogRatioConservative = "log_ratio_conservative";
inline constexpr std::string_view kResamples = "bootstrap_resamples";
inline constexpr std::string_view kConfidence = "confidence";
inline constexpr std::string_view kRuns = "runs";
// attributes of hypotheses/<column>/<track>
inline constexpr std::string_view kInsidePrefix = "inside_percentile_";  ///< + k [+ _low, _high], k = 1..3
inline constexpr std::string_view kLogLikelihood = "log_likelihood";     ///< [+ _low, _high]
inline constexpr std::string_view kLive = "live";                        ///< [rows] i64 dataset: live runs
inline constexpr std::string_view kReach = "reach";  ///< [rows] i64 dataset: live runs >= the row's value
/// [rows, runs] f64 dataset: each run's value at each record row (a span row: its maximum over the span), NaN
/// where the run is not live
inline constexpr std::string_view kRunValues = "run_values";
}  // namespace hypotheses

}  // namespace stats

}  // namespace breakup::io::campaign_layout
