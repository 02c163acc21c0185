#include "arkiosk/app/cli.hpp"

int main(int argc, char** argv) { return arkiosk::app::run_cli(argc, argv); }
