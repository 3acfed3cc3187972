# Floor 3: the evaluation suite and its score. Sees controllers only as callbacks, so it
# knows neither networks nor DDS.
softarm_library(NAME eval SOURCES evaluation.cc ranking.cc DEPS softarm::env softarm::proto)
