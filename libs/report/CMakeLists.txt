# Floor 5 (no DDS, no networks): the studies behind `softarm report`, `softarm plot-eval`
# and `softarm train`'s end-of-run figures, and the metrics log's one writer and reader.
# Controllers come in as eval::Controller callbacks; the CLI reads files and flags.
softarm_library(NAME report
  SOURCES metrics_log.cc training_history.cc tables.cc paper_figures.cc robustness.cc
          speed_sweep.cc comparison.cc policy_evaluation.cc workspace_suite.cc
  DEPS softarm::eval softarm::env softarm::plot_eval softarm::plot softarm::proto
  PRIVATE_DEPS softarm::util nlohmann_json::nlohmann_json)
