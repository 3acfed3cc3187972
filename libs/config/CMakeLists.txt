# Floor 0: configuration keys declared next to the settings they set, and their loader.
# Knows nothing of the settings themselves.
softarm_library(NAME config SOURCES keys.cc loader.cc)
