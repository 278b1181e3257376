// The `handeye` executable: main window without a command, headless command otherwise.
#include "cli.h"

int main(int argc, char** argv) { return handeye::app::runMain(argc, argv); }
