# libs/plot is on floor 5 because of plot_eval (below); softarm::plot itself needs util
# alone: dependency-free SVG line charts, which know nothing of arms or policies (series
# of numbers in, SVG out).
softarm_library(NAME plot SOURCES svg_chart.cc text_metrics.cc DEPS softarm::util)
# The paper's Fig. 2/3 figures from evaluation traces (`softarm play --plot`, `softarm
# plot-eval`; above libs/eval), kept apart so that the chart writer stays dependency-free.
softarm_library(NAME plot_eval SOURCES eval_figures.cc DEPS softarm::plot softarm::eval)
