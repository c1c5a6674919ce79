#include "tools/sightline/command.h"

int main(int argc, char** argv) { return sightline::cli::RunSightline(argc, argv); }
