# Tests of libs/report, on small synthetic logs and the IK baseline as the controller.
softarm_test(NAME report_test
  SOURCES metrics_log_test.cc training_history_test.cc tables_test.cc paper_figures_test.cc
          robustness_test.cc speed_sweep_test.cc comparison_test.cc
          figure_bounds_test.cc workspace_suite_test.cc
  DEPS softarm::report)
