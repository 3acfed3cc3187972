# Floor 3: the evaluation suite and its score. Sees controllers only as callbacks, so it
# knows neither networks nor DDS.
# reports_codec.cc: EvalReport to its message (validated by libs/wire/reports.h).
softarm_library(NAME eval SOURCES evaluation.cc ranking.cc reports_codec.cc
                DEPS softarm::env softarm::proto softarm::wire)
