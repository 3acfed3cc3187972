softarm_library(NAME util SOURCES flags.cc atomic_file.cc)
