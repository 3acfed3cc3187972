softarm_test(NAME plot_test SOURCES svg_chart_test.cc eval_figures_test.cc DEPS softarm::plot_eval)
