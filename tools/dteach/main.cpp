// dteach: one binary, subcommands registered from one file each.
#include <cstdio>
#include <exception>

#include "dteach/core/error.hpp"
#include "subcommands.hpp"

int main(int argc, char** argv) {
  CLI::App app{"dteach: direct-teaching toolkit (double-tap recognition, scoring, simulation)"};
  app.require_subcommand(1);
  dteach::cli::register_inspect(app);
  dteach::cli::register_convert(app);
  dteach::cli::register_recognize(app);
  dteach::cli::register_score(app);
  dteach::cli::register_synth(app);
  dteach::cli::register_estimate(app);
  dteach::cli::register_teach(app);
  dteach::cli::register_replay(app);
  dteach::cli::register_tune(app);
  dteach::cli::register_identify(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const dteach::cli::Exit& e) {
    return e.code;
  } catch (const dteach::Error& e) {
    std::fprintf(stderr, "dteach: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "dteach: internal error: %s\n", e.what());
    return 3;
  }
  return 0;
}
