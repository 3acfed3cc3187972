// softarm: train, watch, pull and play soft-arm control policies; see `softarm --help`.
#include "services/cli/cli_app.h"

int main(int argc, char** argv) { return softarm::cli::CliApp().Run(argc, argv); }
