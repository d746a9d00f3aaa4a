// dteach: one binary, subcommands registered from one file each.
#include <cstdio>
#include <exception>
#include <string>

#include "dteach/core/error.hpp"
#include "dteach/core/interrupt.hpp"
#include "subcommands.hpp"

int main(int argc, char** argv) {
  // Ctrl-C or a kill mid-run must not leave a partial output or a stray temporary behind.
  dteach::remove_temporaries_on_signal();
  CLI::App app{"dteach: direct-teaching toolkit (double-tap recognition, scoring, simulation)"};
  // The project version, and the commit it was built from when the sources are a git checkout.
  app.set_version_flag("--version", std::string("dteach ") + DTEACH_VERSION);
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
  dteach::cli::register_report(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help / --version print and exit 0; a usage error is one line and exit 2 like every
    // other bad input (CLI11's own codes, 101-127, would make scripts special-case them).
    if (e.get_exit_code() == 0) return app.exit(e);
    if (app.get_subcommands().empty() && argc > 1 && argv[1][0] != '-') {
      std::string known;
      for (const CLI::App* sub : app.get_subcommands({})) known += (known.empty() ? "" : ", ") + sub->get_name();
      std::fprintf(stderr, "dteach: error: unknown subcommand '%s' (expected one of: %s)\n", argv[1],
                   known.c_str());
      return 2;
    }
    std::fprintf(stderr, "dteach: error: %s (run with --help for usage)\n", e.what());
    return 2;
  } catch (const dteach::cli::Exit& e) {
    return e.code;
  } catch (const dteach::Error& e) {
    std::fprintf(stderr, "dteach: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "dteach: internal error: %s\n", e.what());
    return 3;
  }
  // Every subcommand checks its own writes (write_stdout); this catches any that did not, so a
  // lost report is never a success.
  if (std::fflush(stdout) != 0 || std::ferror(stdout) != 0) {
    std::fprintf(stderr, "dteach: error: cannot write to standard output\n");
    return 2;
  }
  return 0;
}
