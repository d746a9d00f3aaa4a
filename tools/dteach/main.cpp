// dteach: one binary, subcommands registered from one file each.
#include <algorithm>
#include <csignal>
#include <cstdio>
#include <exception>
#include <string>
#include <string_view>
#include <vector>

#include "dteach/core/error.hpp"
#include "dteach/core/interrupt.hpp"
#include "subcommands.hpp"
#include "version.hpp"

namespace {
/// True when a subcommand of `app`, at any depth, has an option called `name` ("--seed", "-o").
bool option_below(const CLI::App& app, const std::string& name) {
  for (const CLI::App* sub : app.get_subcommands({})) {
    if (sub->get_option_no_throw(name) != nullptr || option_below(*sub, name)) return true;
  }
  return false;
}

/// `app`'s own options as they are written: "--help and --version".
std::string own_options(const CLI::App& app) {
  std::string names;
  const std::vector<const CLI::Option*> opts = app.get_options();
  for (std::size_t k = 0; k < opts.size(); ++k) {
    const CLI::Option* o = opts[k];
    const std::string n =
        o->get_lnames().empty() ? "-" + o->get_snames().front() : "--" + o->get_lnames().front();
    names += (k == 0 ? "" : (k + 1 == opts.size() ? " and " : ", ")) + n;
  }
  return names;
}

/// The arguments as CLI11 should read them. CLI11 2.1 takes "--name=" (an equals sign with
/// nothing after it) for a bare "--name" and then swallows the next argument as its value, so a
/// mistyped empty value surfaced as another option's error; "--name" "" hands the option its
/// empty value, which it then refuses (or takes) in its own words. After "--" nothing is an
/// option. Only an option of the subcommand being read that takes a value is split: a flag given
/// "--force=" is the flag (CLI11's reading), and a name the subcommand does not know is left for
/// CLI11 to refuse as it is. A short option written "-o=x" is refused (`refusal` set): CLI11 and
/// getopt read its value as "=x", so the output would be a file named "=x". An option before the
/// subcommand's name is refused too (`refusal`), naming it. A request for help (-h, --help, not
/// an option's value) anywhere before "--" wins over these refusals, as it does over a missing or
/// unknown option: help runs nothing. (CLI11 checks values before help, so a bad value still is
/// an error.)
std::vector<std::string> cli_arguments(const CLI::App& app, int argc, char** argv,
                                       std::string& refusal) {
  std::vector<std::string> args{argv[0]};
  bool help = false;
  const CLI::App* sub = &app;
  std::string path = "dteach";  // the subcommands read so far
  // A word that names no subcommand where one is expected: CLI11's "unknown subcommand" follows,
  // and an option after it is not "misplaced".
  bool stray = false;
  // The subcommand's option of that name if it takes a value, else null.
  const auto value_option = [&](const std::string& name) -> const CLI::Option* {
    const CLI::Option* opt = sub->get_option_no_throw(name);
    return opt != nullptr && opt->get_items_expected_min() > 0 ? opt : nullptr;
  };
  // Values CLI11 still owes the last option read: it takes them whatever they look like ("-h",
  // "--"), so such a word is that option's value, not a request for help or the end of options.
  std::size_t owed = 0;
  // CLI11 drops the empty entries of a comma-separated list, so "--gain 1,,2" became two gains
  // and a list one value short could still have the expected length: an empty entry is refused.
  std::string list_option;  // the list option whose value is owed, if any
  const auto check_list = [&](const std::string& option, const std::string& value) {
    const CLI::Option* opt = sub->get_option_no_throw(option);
    if (opt == nullptr || opt->get_delimiter() == '\0' || !refusal.empty() || value.empty()) return;
    const char d = opt->get_delimiter();
    if (value.front() == d || value.back() == d ||
        value.find(std::string(2, d)) != std::string::npos) {
      refusal = option + ": '" + value + "' has an empty entry (entries are separated by one '" +
                std::string(1, d) + "' each)";
    }
  };
  int i = 1;
  for (; i < argc; ++i) {
    std::string a = argv[i];
    if (owed > 0) {
      --owed;
      if (!list_option.empty()) check_list(list_option, a);
      if (owed == 0 && !list_option.empty()) {
        // An option taking several words (--what a b,c) gets the following ones too, up to the
        // next option: check those as well.
        const CLI::Option* opt = sub->get_option_no_throw(list_option);
        if (opt == nullptr || opt->get_items_expected_max() <= 1) list_option.clear();
      }
      args.push_back(std::move(a));
      continue;
    }
    if (!list_option.empty() && !a.starts_with('-')) {
      check_list(list_option, a);
      args.push_back(std::move(a));
      continue;
    }
    list_option.clear();
    if (a == "--") break;
    // The help and version flags of the (sub)command being read, by CLI11's own names for them.
    for (const CLI::Option* flag :
         {sub->get_help_ptr(), sub->get_help_all_ptr(), sub->get_version_ptr()}) {
      help = help || (flag != nullptr && flag->check_name(a));
    }
    const std::string name = a.substr(0, a.find('='));
    // An option written alone ("--name", "-n") owes its values; "--name=v" and "-nv" carry one.
    if (a.size() >= 2 && a[0] == '-' && name.size() == a.size() && (a[1] == '-' || a.size() == 2)) {
      const CLI::Option* opt = sub->get_option_no_throw(a);
      owed = opt == nullptr
                 ? 0
                 : static_cast<std::size_t>(std::max(
                       0, std::min(opt->get_type_size_min(), opt->get_items_expected_min())));
      if (owed > 0) list_option = a;
    } else if (a.rfind("--", 0) == 0 && name.size() < a.size()) {
      check_list(name, a.substr(name.size() + 1));
    }
    if (a.size() > 1 && a[0] == '-' && refusal.empty() && !stray &&
        !sub->get_subcommands({}).empty() && sub->get_option_no_throw(name) == nullptr &&
        option_below(*sub, name)) {
      // An option of a subcommand given before that subcommand's name: CLI11 set it aside and
      // then said the subcommand's own "--seed" was "required", naming the very option given.
      refusal = a + ": an option goes after the subcommand it belongs to (" + path +
                " SUBCOMMAND " + a + " ...); before it only " + own_options(*sub);
    } else if (a.rfind('-', 0) != 0) {
      bool named = false;
      for (const CLI::App* next : sub->get_subcommands({})) {
        if (next->check_name(a)) {
          sub = next;
          path += " " + next->get_name();
          named = true;
        }
      }
      stray = stray || (!named && !sub->get_subcommands({}).empty());
    } else if (a.size() > 3 && a.rfind("--", 0) == 0 && a.find('=') == a.size() - 1) {
      a.pop_back();
      if (value_option(a) != nullptr) {
        args.push_back(std::move(a));
        args.emplace_back();
        continue;
      }
      a.push_back('=');
    } else if (a.size() >= 3 && a[1] != '-' && a[2] == '=' && refusal.empty()) {
      const std::string flag = a.substr(0, 2);
      if (const CLI::Option* opt = value_option(flag)) {
        const std::string value = a.substr(3);
        const std::vector<std::string>& long_names = opt->get_lnames();
        refusal = a + ": a short option takes its value after a space (" + flag + " " +
                  (value.empty() ? opt->get_type_name() : value) + ")";
        if (!value.empty()) {
          if (!long_names.empty()) refusal += " or as --" + long_names.front() + "=" + value;
          refusal += "; a value that really starts with '=' goes after a space (" + flag + " =" +
                     value + ")";
        }
      }
    }
    args.push_back(std::move(a));
  }
  if (help) refusal.clear();
  args.insert(args.end(), argv + i, argv + argc);
  return args;
}
/// CLI11's "Could not convert: --tol = abc" (a number option given text: whole-number options
/// have their own check) in dteach's words, naming the option and the value; any other message
/// as it is.
std::string conversion_message(const CLI::App& app, const CLI::ParseError& e) {
  const std::string what = e.what();
  const std::string prefix = "Could not convert: ";
  const std::size_t eq = what.find(" = ");
  if (dynamic_cast<const CLI::ConversionError*>(&e) == nullptr || what.rfind(prefix, 0) != 0 ||
      eq == std::string::npos)
    return what;
  const std::string name = what.substr(prefix.size(), eq - prefix.size());
  const std::string value = what.substr(eq + 3);
  // The option, in the subcommand read or a command above it: a list option (--gain 1,2,...)
  // says so; a flag given a value (--force=abc) is not a number.
  const CLI::App* cmd = &app;
  while (!cmd->get_subcommands().empty()) cmd = cmd->get_subcommands().front();
  const CLI::Option* opt = nullptr;
  for (; cmd != nullptr && opt == nullptr; cmd = cmd->get_parent()) {
    opt = cmd->get_option_no_throw(name);
  }
  if (opt != nullptr && opt->get_items_expected_max() == 0)
    return name + ": '" + value + "': a flag takes no value (or true / false)";
  return name + ": '" + value + "' is not " +
         (opt != nullptr && opt->get_items_expected_max() > 1 ? "a list of numbers separated by ','"
                                                              : "a number");
}

}  // namespace

int main(int argc, char** argv) {
  // Ctrl-C or a kill mid-run must not leave a partial output or a stray temporary behind.
  dteach::remove_temporaries_on_signal();
  // Past a file size limit (ulimit -f) a write then fails with EFBIG, reported as any failed
  // write, instead of SIGXFSZ ending the run with its temporaries left behind (as Python does).
  std::signal(SIGXFSZ, SIG_IGN);
  CLI::App app{"dteach: direct-teaching toolkit (double-tap recognition, scoring, simulation)"};
  // The project version, and the commit it was built from when the sources are a git checkout.
  app.set_version_flag("--version", std::string(dteach::cli::version()));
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
  dteach::cli::refuse_empty_values(app);
  std::string refusal;
  std::vector<std::string> args = cli_arguments(app, argc, argv, refusal);
  if (!refusal.empty()) {
    std::fprintf(stderr, "dteach: error: %s\n", refusal.c_str());
    return 2;
  }
  std::vector<char*> cargs;
  for (std::string& a : args) cargs.push_back(a.data());
  try {
    app.parse(static_cast<int>(cargs.size()), cargs.data());
  } catch (const CLI::ParseError& e) {
    // --help / --version print and exit 0; a usage error is one line and exit 2 like every
    // other bad input (CLI11's own codes, 101-127, would make scripts special-case them).
    if (e.get_exit_code() == 0) return app.exit(e);
    // The command that wanted a subcommand: the last one named (`dteach synth bogus`), and
    // the word after it, when that is not an option, is the misspelt one.
    const CLI::App* cur = &app;
    std::size_t at = 1;
    std::string path = "dteach";
    while (!cur->get_subcommands().empty() && at < args.size() &&
           args[at] == cur->get_subcommands().front()->get_name()) {
      cur = cur->get_subcommands().front();
      path += " " + cur->get_name();
      ++at;
    }
    if (cur->get_subcommands().empty() && !cur->get_subcommands({}).empty()) {
      std::string known;
      for (const CLI::App* sub : cur->get_subcommands({}))
        known += (known.empty() ? "" : ", ") + sub->get_name();
      if (at >= args.size()) {
        std::fprintf(stderr, "dteach: error: '%s' needs a subcommand (one of: %s)\n", path.c_str(),
                     known.c_str());
        return 2;
      }
      if (args[at].rfind('-', 0) == 0) {
        // An option where the subcommand's name goes (`dteach synth --seed 1`).
        std::fprintf(stderr,
                     "dteach: error: '%s' needs a subcommand before its options, not '%s' (one "
                     "of: %s)\n",
                     path.c_str(), args[at].c_str(), known.c_str());
        return 2;
      }
      std::fprintf(stderr, "dteach: error: unknown subcommand '%s'%s (expected one of: %s)\n",
                   args[at].c_str(), cur == &app ? "" : (" of '" + path + "'").c_str(),
                   known.c_str());
      return 2;
    }
    std::fprintf(stderr, "dteach: error: %s (run with --help for usage)\n",
                 conversion_message(app, e).c_str());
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
