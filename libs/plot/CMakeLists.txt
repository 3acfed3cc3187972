# Floor 1: dependency-free SVG line charts (softarm::plot), which knows nothing of arms
# or policies: series of numbers in, SVG out.
softarm_library(NAME plot SOURCES svg_chart.cc text_metrics.cc DEPS softarm::util)
# Floor 3: the paper's Fig. 2/3 figures from evaluation traces (`softarm play --plot`,
# `softarm plot-eval`), kept apart so that the chart writer stays dependency-free.
softarm_library(NAME plot_eval SOURCES eval_figures.cc DEPS softarm::plot softarm::eval)
