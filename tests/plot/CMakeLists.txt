softarm_test(NAME plot_test SOURCES svg_chart_test.cc DEPS softarm::plot)
